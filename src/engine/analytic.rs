//! The analytic build: the linear model of [`crate::model`] stepped exactly.
//!
//! Between two samples the road under each wheel is a straight line, so the state moves by an exact
//! first-order-hold recurrence x_{k+1} = Φ x_k + Γ₀ d_k + Γ₁ d_{k+1}, with d the road heights
//! measured from those the car stands on at t = 0. Φ, Γ₀ and Γ₁ come from one matrix exponential of
//! the system augmented with the input and its per-step increment (see `docs/model.md`). A classic
//! RK4 integration of the continuous equations with the same piecewise-linear input is the
//! independent check ([`Integrator::RungeKutta`]).
//!
//! The state recurrence ([`Stepper`]) is separate from the channel evaluation ([`OutputMap`]) so a
//! caller that needs three channels does not pay for eighteen.

use crate::channels::{self, Sample, Traces, N_CHANNELS};
use crate::engine::registry::{self, BuildSettings, Entry, Overrides, Table};
use crate::engine::{BuildError, Engine, Streaming};
use crate::model::{wheel_dof, MatX, MatXW, Model, StateSpace, StaticState, VecX, NQ, NX};
use crate::road::{RoadUnderWheels, WheelInputs};
use crate::vehicle::{Corner, Vehicle};
use nalgebra::{Complex, SMatrix, SVector};
use std::path::Path;

/// How the build advances the state from one sample to the next.
#[derive(
    Debug,
    Clone,
    Copy,
    PartialEq,
    Eq,
    Default,
    clap::ValueEnum,
    serde::Deserialize,
    serde::Serialize,
)]
#[serde(rename_all = "snake_case")]
pub enum Integrator {
    /// Matrix exponential with first-order hold: exact for a piecewise-linear road.
    #[default]
    Exact,
    /// Classic RK4 of the continuous equations at a sub-step fine enough to agree with the exact
    /// recurrence to about 1e-9: an independent check of the discretisation.
    #[value(name = "rk")]
    #[serde(rename = "rk")]
    RungeKutta,
}

/// A deliberate modelling error, for the harness's mutation self-test: each is a mistake that has
/// been made in practice, and the comparison against the multibody build must catch it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Fault {
    /// The damper force at this corner has the wrong sign.
    FlippedDamper(Corner),
    /// a and b exchanged: the CG placed the wrong way between the axles.
    SwappedAxleDistances,
    /// Roll inertia 10 % too large.
    RollInertiaOff,
    /// The rear wheels fed the front wheels' inputs (no wheelbase delay).
    RearDelayOmitted,
    /// The body equation's spring term written ks·(z_body_corner − w) with the road height in place
    /// of the wheel height (an error found in published full-car models).
    SpringOnRoadHeight,
}

/// Ratio of the roll inertia used by [`Fault::RollInertiaOff`] to the true one.
const ROLL_INERTIA_FAULT: f64 = 1.1;

/// The analytic build. `Analytic::default()` steps exactly with no fault.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Analytic {
    integrator: Integrator,
    fault: Option<Fault>,
}

impl Analytic {
    pub fn new(integrator: Integrator) -> Self {
        Analytic {
            integrator,
            fault: None,
        }
    }

    /// The same build with a modelling error injected (see [`Fault`]).
    pub fn with_fault(self, fault: Fault) -> Self {
        Analytic {
            fault: Some(fault),
            ..self
        }
    }

    pub fn integrator(&self) -> Integrator {
        self.integrator
    }

    pub fn fault(&self) -> Option<Fault> {
        self.fault
    }

    /// What the build feeds its model at one sample: the given heights and rates, or, with
    /// [`Fault::RearDelayOmitted`], the rear wheels given the front wheel of their side.
    fn fed(&self, (mut h, mut r): ([f64; 4], [f64; 4])) -> ([f64; 4], [f64; 4]) {
        if self.fault == Some(Fault::RearDelayOmitted) {
            for (rear, front) in [
                (Corner::RearLeft, Corner::FrontLeft),
                (Corner::RearRight, Corner::FrontRight),
            ] {
                h[rear.index()] = h[front.index()];
                r[rear.index()] = r[front.index()];
            }
        }
        (h, r)
    }
}

/// The equations one analytic run steps: the vehicle and model as built (a fault changes them
/// here, once, so the stepping loop never sees it) and their first-order form.
#[derive(Debug, Clone, PartialEq)]
pub struct LinearSystem {
    pub vehicle: Vehicle,
    pub model: Model,
    pub state_space: StateSpace,
}

impl LinearSystem {
    pub fn new(vehicle: &Vehicle, fault: Option<Fault>) -> LinearSystem {
        let mut vehicle = vehicle.clone();
        match fault {
            Some(Fault::FlippedDamper(corner)) => {
                let c = &mut vehicle.corners[corner.index()];
                c.damping = -c.damping;
            }
            Some(Fault::SwappedAxleDistances) => {
                let b = &mut vehicle.body;
                std::mem::swap(&mut b.cg_to_front_axle, &mut b.cg_to_rear_axle);
            }
            Some(Fault::RollInertiaOff) => vehicle.body.roll_inertia *= ROLL_INERTIA_FAULT,
            Some(Fault::RearDelayOmitted | Fault::SpringOnRoadHeight) | None => {}
        }
        let mut model = Model::new(&vehicle);
        if fault == Some(Fault::SpringOnRoadHeight) {
            // The correct body force ks·(z_w − r·q_b)·r couples the body to the wheel through
            // K[b, w] = −ks·r_b; the faulty one couples it to the road instead.
            for corner in Corner::ALL {
                let ks = vehicle.corner(corner).spring_stiffness;
                let r = model.corner_arm[corner.index()];
                for (b, rb) in r.iter().enumerate() {
                    model.stiffness[(b, wheel_dof(corner))] += ks * rb;
                    model.road_stiffness[(b, corner.index())] += ks * rb;
                }
            }
        }
        let state_space = model.state_space();
        LinearSystem {
            vehicle,
            model,
            state_space,
        }
    }

    /// Static equilibrium on a road with these heights under the wheels. A uniform offset is an
    /// exact rigid heave, so the heights are taken from their mean first: roads carry absolute
    /// elevations of hundreds of metres, which would otherwise cost digits in every deflection.
    pub fn static_state(&self, heights: [f64; 4]) -> StaticState {
        let mean = heights.iter().sum::<f64>() / 4.0;
        StaticState::solve(&self.vehicle, &self.model, heights.map(|h| h - mean))
    }
}

/// Every channel as an affine function of the state deviation x, the road-height deviation d and
/// the road rate ẇ: y = S x + H d + R ẇ + y₀. y₀ is zero except for the tyre channels, which are
/// total loads and carry the static load.
#[derive(Debug, Clone, PartialEq)]
pub struct OutputMap {
    state: SMatrix<f64, N_CHANNELS, NX>,
    height: SMatrix<f64, N_CHANNELS, 4>,
    rate: SMatrix<f64, N_CHANNELS, 4>,
    offset: [f64; N_CHANNELS],
}

impl OutputMap {
    pub fn new(system: &LinearSystem, static_state: &StaticState) -> OutputMap {
        let ss = &system.state_space;
        let mut state = SMatrix::<f64, N_CHANNELS, NX>::zeros();
        let mut height = SMatrix::<f64, N_CHANNELS, 4>::zeros();
        let mut rate = SMatrix::<f64, N_CHANNELS, 4>::zeros();
        let mut offset = [0.0; N_CHANNELS];
        for dof in 0..3 {
            state[(channels::HEAVE + dof, dof)] = 1.0;
            // The body accelerations are rows of the equations of motion themselves.
            state
                .row_mut(channels::HEAVE_ACC + dof)
                .copy_from(&ss.a.row(NQ + dof));
            height
                .row_mut(channels::HEAVE_ACC + dof)
                .copy_from(&ss.b_height.row(NQ + dof));
            rate.row_mut(channels::HEAVE_ACC + dof)
                .copy_from(&ss.b_rate.row(NQ + dof));
        }
        for corner in Corner::ALL {
            let (i, w) = (corner.index(), wheel_dof(corner));
            let p = system.vehicle.corner(corner);
            state[(channels::wheel(corner), w)] = 1.0;
            let r = system.model.corner_arm[i];
            let susp = channels::susp(corner);
            state[(susp, w)] = 1.0;
            for (b, rb) in r.iter().enumerate() {
                state[(susp, b)] = -rb;
            }
            let tyre = channels::tyre(corner);
            state[(tyre, w)] = -p.tyre_stiffness;
            state[(tyre, NQ + w)] = -p.tyre_damping;
            height[(tyre, i)] = p.tyre_stiffness;
            rate[(tyre, i)] = p.tyre_damping;
            offset[tyre] = static_state.corners[i].tyre_load;
        }
        OutputMap {
            state,
            height,
            rate,
            offset,
        }
    }

    /// All channels.
    pub fn sample(&self, x: &[f64; NX], d: &[f64; 4], rate: &[f64; 4]) -> Sample {
        let y = self.state * SVector::from(*x)
            + self.height * SVector::from(*d)
            + self.rate * SVector::from(*rate);
        std::array::from_fn(|c| y[c] + self.offset[c])
    }

    /// One channel (index as in [`channels::NAMES`]).
    pub fn channel(&self, c: usize, x: &[f64; NX], d: &[f64; 4], rate: &[f64; 4]) -> f64 {
        self.offset[c]
            + self.state.row(c).dot(&SVector::from(*x).transpose())
            + self.height.row(c).dot(&SVector::from(*d).transpose())
            + self.rate.row(c).dot(&SVector::from(*rate).transpose())
    }
}

impl OutputMap {
    /// Three channels (indices as in [`channels::NAMES`]) packed for a loop that evaluates them
    /// every sample: column-major over [x; d; ẇ], the three rows side by side (padded to four),
    /// so the evaluation is a run of independent vector multiply-adds with no reduction.
    pub fn rows(&self, channels: [usize; 3]) -> AccRows {
        let mut columns = [[0.0; 4]; NX + 8];
        for (r, &c) in channels.iter().enumerate() {
            for (j, column) in columns[..NX].iter_mut().enumerate() {
                column[r] = self.state[(c, j)];
            }
            for i in 0..4 {
                columns[NX + i][r] = self.height[(c, i)];
                columns[NX + 4 + i][r] = self.rate[(c, i)];
            }
        }
        let mut offset = [0.0; 4];
        for (r, &c) in channels.iter().enumerate() {
            offset[r] = self.offset[c];
        }
        AccRows { columns, offset }
    }
}

/// Three rows of an [`OutputMap`], packed by [`OutputMap::rows`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AccRows {
    columns: [[f64; 4]; NX + 8],
    offset: [f64; 4],
}

impl AccRows {
    /// The three channels at state deviation `x`, road-height deviation `d` and road rate `rate`.
    #[inline]
    pub fn eval(&self, x: &[f64; NX], d: &[f64; 4], rate: &[f64; 4]) -> [f64; 3] {
        let mut y = self.offset;
        let inputs = x.iter().chain(d).chain(rate);
        for (column, &z) in self.columns.iter().zip(inputs) {
            for r in 0..4 {
                y[r] += column[r] * z;
            }
        }
        [y[0], y[1], y[2]]
    }
}

/// Rows of the packed recurrence: NX padded to a multiple of four f64 (one AVX register).
const ROWS: usize = 16;
/// Columns: d_k, d_{k+1}, then the state.
const COLS: usize = 8 + NX;
/// [Γ₀ | Γ₁ | Φ] column-major, so that x_{k+1} = Σ_j column_j · z_j is a run of vector FMAs across
/// the outputs. The input columns come first: they do not depend on the previous step, so the
/// processor runs them ahead and only the Φ columns lie on the step-to-step dependency chain.
type Packed = [[f64; ROWS]; COLS];

/// The exact first-order-hold recurrence for one time step.
#[derive(Debug, Clone, PartialEq)]
pub struct Discretisation {
    pub dt: f64,
    pub phi: MatX,
    pub gamma0: MatXW,
    pub gamma1: MatXW,
    packed: Box<Packed>,
}

impl Discretisation {
    /// With ξ = [x; d; v], v = d_{k+1} − d_k the input's increment over the step (constant on it),
    /// dξ/dt = [[A, B_h, B_r/Δt], [0, 0, I/Δt], [0, 0, 0]] ξ, so exp of Δt times that matrix holds
    /// Φ, the response to d_k and the response to v. Scaling the rate by Δt keeps the augmented
    /// matrix balanced.
    pub fn exact(ss: &StateSpace, dt: f64) -> Discretisation {
        const N: usize = NX + 8;
        let mut f = SMatrix::<f64, N, N>::zeros();
        f.fixed_view_mut::<NX, NX>(0, 0).copy_from(&(ss.a * dt));
        f.fixed_view_mut::<NX, 4>(0, NX)
            .copy_from(&(ss.b_height * dt));
        f.fixed_view_mut::<NX, 4>(0, NX + 4).copy_from(&ss.b_rate);
        for i in 0..4 {
            f[(NX + i, NX + 4 + i)] = 1.0;
        }
        let e = f.exp();
        let phi: MatX = e.fixed_view::<NX, NX>(0, 0).into_owned();
        let from_height: MatXW = e.fixed_view::<NX, 4>(0, NX).into_owned();
        let from_increment: MatXW = e.fixed_view::<NX, 4>(0, NX + 4).into_owned();
        // Φx + E_d d_k + E_v (d_{k+1} − d_k)
        let gamma0 = from_height - from_increment;
        let gamma1 = from_increment;
        let mut packed: Box<Packed> = Box::new([[0.0; ROWS]; COLS]);
        for r in 0..NX {
            for j in 0..NX {
                packed[8 + j][r] = phi[(r, j)];
            }
            for i in 0..4 {
                packed[i][r] = gamma0[(r, i)];
                packed[4 + i][r] = gamma1[(r, i)];
            }
        }
        Discretisation {
            dt,
            phi,
            gamma0,
            gamma1,
            packed,
        }
    }
}

/// A build's state advance from one sample to the next, given the road heights at the next one.
pub trait Step {
    /// Advances one sample; `heights` are the absolute road heights at the new instant. Returns the
    /// state deviation from static equilibrium, [q; q̇].
    fn step(&mut self, heights: [f64; 4]) -> &[f64; NX];
}

/// Streams the exact recurrence.
pub struct Stepper<'a> {
    packed: &'a Packed,
    fma: bool,
    x: [f64; ROWS],
    reference: [f64; 4],
    d: [f64; 4],
}

impl<'a> Stepper<'a> {
    /// At rest in static equilibrium on a road with `heights` under the wheels.
    pub fn new(disc: &'a Discretisation, heights: [f64; 4]) -> Self {
        Stepper::from_state(disc, [0.0; NX], heights)
    }

    /// From a state deviation `x` (from static equilibrium on `heights`).
    pub fn from_state(disc: &'a Discretisation, x: [f64; NX], heights: [f64; 4]) -> Self {
        let mut padded = [0.0; ROWS];
        padded[..NX].copy_from_slice(&x);
        Stepper {
            packed: &disc.packed,
            fma: has_avx2_fma(),
            x: padded,
            reference: heights,
            d: [0.0; 4],
        }
    }

    pub fn state(&self) -> &[f64; NX] {
        self.x.first_chunk().expect("ROWS ≥ NX")
    }
}

impl Stepper<'_> {
    /// The whole step, generic over the multiply-add so that the AVX2 copy holds the input
    /// bookkeeping as well as the recurrence.
    #[inline(always)]
    fn advance<const FMA: bool>(&mut self, heights: [f64; 4]) {
        let mut z = [0.0; COLS];
        z[..4].copy_from_slice(&self.d);
        self.d = std::array::from_fn(|i| heights[i] - self.reference[i]);
        z[4..8].copy_from_slice(&self.d);
        z[8..].copy_from_slice(&self.x[..NX]);
        self.x = recurrence::<FMA, ROWS>(self.packed, &z);
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2,fma")]
    fn advance_avx2_fma(&mut self, heights: [f64; 4]) {
        self.advance::<true>(heights)
    }
}

impl Step for Stepper<'_> {
    #[inline]
    fn step(&mut self, heights: [f64; 4]) -> &[f64; NX] {
        if self.fma {
            #[cfg(target_arch = "x86_64")]
            // SAFETY: `fma` is true only when the CPU reports AVX2 and FMA.
            unsafe {
                self.advance_avx2_fma(heights)
            }
        } else {
            self.advance::<false>(heights)
        }
        self.state()
    }
}

/// Rows of the dense fused recurrence: the state's NX, then three output channels, padded to a
/// multiple of four.
const FUSED_ROWS: usize = 20;

/// Largest entry of V⁻¹ΦV outside its 2×2 diagonal blocks, relative to its largest entry, for
/// which the modal form is used. With an accurate, well-conditioned V those entries are rounding:
/// about 1e-15, up to a few 1e-13 for cars with two modes of nearly the same frequency. A
/// nearly defective A (a mode near critical damping with no coupling to break the tie) gives an
/// ill-conditioned V and 1e-8. The modal form drops them, which perturbs Φ by that much; over a
/// run a mode sums what they couple into it for up to 1/|e^{λ_a Δt} − e^{λ_b Δt}| steps, and the
/// two forms agree to 1e-10 on the worst random cars of the tests.
const MODAL_TOLERANCE: f64 = 1e-12;

/// The exact recurrence with three output channels evaluated in the same pass. The outputs at t_k
/// are affine in x_k, d_k and the step's rate (d_{k+1} − d_k)/Δt, so one pass per step gives the
/// state at t_{k+1} and the outputs at t_k.
///
/// The pass runs in the modal coordinates of A ([`Modal`]), which costs a fraction of the dense
/// product; when A has no well-conditioned real eigenbasis (a defective or nearly defective A)
/// it multiplies the dense [Γ₀ | Γ₁ | Φ] with the output rows appended instead. Both are the same
/// exact recurrence and agree to rounding.
pub struct FusedStepper {
    form: Form,
    fma: bool,
    offset: [f64; 4],
    reference: [f64; 4],
    d: [f64; 4],
}

enum Form {
    Modal(Box<Modal>),
    Dense(Box<Dense>),
}

/// Three output channels over the inputs of one step: y_k = C x_k + E d_k + F d_{k+1}, the rate
/// of the step ahead being (d_{k+1} − d_k)/Δt.
struct OutputRows {
    state: SMatrix<f64, 3, NX>,
    now: SMatrix<f64, 3, 4>,
    next: SMatrix<f64, 3, 4>,
}

impl OutputRows {
    fn new(rows: &AccRows, dt: f64) -> OutputRows {
        let inv_dt = 1.0 / dt;
        OutputRows {
            state: SMatrix::from_fn(|c, j| rows.columns[j][c]),
            now: SMatrix::from_fn(|c, i| {
                rows.columns[NX + i][c] - rows.columns[NX + 4 + i][c] * inv_dt
            }),
            next: SMatrix::from_fn(|c, i| rows.columns[NX + 4 + i][c] * inv_dt),
        }
    }
}

impl FusedStepper {
    /// At rest in static equilibrium on a road with `heights` under the wheels; `disc` is the
    /// discretisation of `system` and `rows` are the three channels evaluated at each instant,
    /// with the rate of the step ahead.
    pub fn new(
        system: &LinearSystem,
        disc: &Discretisation,
        rows: &AccRows,
        heights: [f64; 4],
    ) -> FusedStepper {
        let outputs = OutputRows::new(rows, disc.dt);
        let form = match Modal::new(system, disc, &outputs) {
            Some(modal) => Form::Modal(Box::new(modal)),
            None => Form::Dense(Box::new(Dense::new(disc, &outputs))),
        };
        FusedStepper {
            form,
            fma: has_avx2_fma(),
            offset: [rows.offset[0], rows.offset[1], rows.offset[2], 0.0],
            reference: heights,
            d: [0.0; 4],
        }
    }

    /// Whether the stepper runs in modal coordinates (false: the dense fallback).
    pub fn is_modal(&self) -> bool {
        matches!(self.form, Form::Modal(_))
    }

    /// Advances to the absolute road `heights` at t_{k+1}; returns the three channels at t_k.
    #[inline]
    pub fn step(&mut self, heights: [f64; 4]) -> [f64; 3] {
        let next = std::array::from_fn(|i| heights[i] - self.reference[i]);
        let y = match &mut self.form {
            #[cfg(target_arch = "x86_64")]
            // SAFETY: `fma` is true only when the CPU reports AVX2 and FMA.
            Form::Modal(modal) if self.fma => unsafe { modal.advance_avx2_fma(&self.d, &next) },
            Form::Modal(modal) => modal.advance::<false>(&self.d, &next),
            #[cfg(target_arch = "x86_64")]
            // SAFETY: as above.
            Form::Dense(dense) if self.fma => unsafe { dense.advance_avx2_fma(&self.d, &next) },
            Form::Dense(dense) => dense.advance::<false>(&self.d, &next),
        };
        self.d = next;
        std::array::from_fn(|c| y[c] + self.offset[c])
    }

    /// The state deviation x at the current instant.
    pub fn state(&self) -> [f64; NX] {
        match &self.form {
            Form::Dense(dense) => dense.x,
            Form::Modal(modal) => modal.state(&self.d),
        }
    }
}

/// [Γ₀ | Γ₁ | Φ] with the output rows appended below the state's, over [d_k; d_{k+1}; x_k].
struct Dense {
    packed: [[f64; FUSED_ROWS]; COLS],
    x: [f64; NX],
}

impl Dense {
    fn new(disc: &Discretisation, outputs: &OutputRows) -> Dense {
        let mut packed = [[0.0; FUSED_ROWS]; COLS];
        for (j, column) in disc.packed.iter().enumerate() {
            packed[j][..ROWS].copy_from_slice(column);
        }
        for c in 0..3 {
            let row = ROWS + c;
            for i in 0..4 {
                packed[i][row] = outputs.now[(c, i)];
                packed[4 + i][row] = outputs.next[(c, i)];
            }
            for j in 0..NX {
                packed[8 + j][row] = outputs.state[(c, j)];
            }
        }
        Dense {
            packed,
            x: [0.0; NX],
        }
    }

    #[inline(always)]
    fn advance<const FMA: bool>(&mut self, d: &[f64; 4], next: &[f64; 4]) -> [f64; 4] {
        let mut z = [0.0; COLS];
        z[..4].copy_from_slice(d);
        z[4..8].copy_from_slice(next);
        z[8..].copy_from_slice(&self.x);
        let y = recurrence::<FMA, FUSED_ROWS>(&self.packed, &z);
        self.x.copy_from_slice(&y[..NX]);
        [y[ROWS], y[ROWS + 1], y[ROWS + 2], y[ROWS + 3]]
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2,fma")]
    #[inline]
    fn advance_avx2_fma(&mut self, d: &[f64; 4], next: &[f64; 4]) -> [f64; 4] {
        self.advance::<true>(d, next)
    }
}

/// The recurrence in the real modal coordinates of A.
///
/// With A V = V Λ, Λ real block diagonal (a 2×2 block per complex pair, a real pair of
/// eigenvalues sharing one), T = V⁻¹ΦV = exp(ΛΔt) is block diagonal too. In z = V⁻¹x the
/// recurrence is z_{k+1} = T z_k + G₀ d_k + G₁ d_{k+1} (G = V⁻¹Γ); in ζ_k = z_k − G₁ d_k it
/// needs d_k alone, ζ_{k+1} = T ζ_k + (T G₁ + G₀) d_k, and T ζ is two lane-wise multiply-adds,
/// p⊙ζ + q⊙swap(ζ), with swap exchanging the two coordinates of each block. With
/// x_k = V(ζ_k + G₁ d_k) the outputs C x_k + E d_k + F d_{k+1} are
/// (C V) ζ_k + (C V G₁ + E) d_k + F d_{k+1}. Nothing is approximated: it is the exact recurrence in
/// another basis.
struct Modal {
    /// Row r of T ζ is p_r ζ_r + q_r ζ_{r^1}: the diagonal and the off-diagonal of each block.
    p: [f64; ROWS],
    q: [f64; ROWS],
    /// Columns of T G₁ + G₀.
    input: [[f64; ROWS]; 4],
    /// The output rows over [ζ_k; d_k; d_{k+1}], column-major, three rows padded to four.
    output: [[f64; 4]; NX + 8],
    /// V and G₁, to give back x.
    basis: MatX,
    lift: MatXW,
    zeta: [f64; ROWS],
}

impl Modal {
    /// None when A has no real eigenbasis in which Φ is block diagonal to [`MODAL_TOLERANCE`].
    fn new(system: &LinearSystem, disc: &Discretisation, outputs: &OutputRows) -> Option<Modal> {
        let basis = real_eigenbasis(system)?;
        let inverse = basis.try_inverse()?;
        let t = block_part(&(inverse * disc.phi * basis))?;
        let lift = inverse * disc.gamma1;
        let input = t * lift + inverse * disc.gamma0;
        let state_out = outputs.state * basis;
        let now = state_out * lift + outputs.now;
        let mut modal = Modal {
            p: [0.0; ROWS],
            q: [0.0; ROWS],
            input: [[0.0; ROWS]; 4],
            output: [[0.0; 4]; NX + 8],
            basis,
            lift,
            zeta: [0.0; ROWS],
        };
        for r in 0..NX {
            modal.p[r] = t[(r, r)];
            modal.q[r] = t[(r, r ^ 1)];
            for i in 0..4 {
                modal.input[i][r] = input[(r, i)];
            }
        }
        for c in 0..3 {
            for j in 0..NX {
                modal.output[j][c] = state_out[(c, j)];
            }
            for i in 0..4 {
                modal.output[NX + i][c] = now[(c, i)];
                modal.output[NX + 4 + i][c] = outputs.next[(c, i)];
            }
        }
        Some(modal)
    }

    /// x = V(ζ + G₁ d) at road-height deviation `d`.
    fn state(&self, d: &[f64; 4]) -> [f64; NX] {
        let zeta = VecX::from_fn(|r, _| self.zeta[r]);
        let x = self.basis * (zeta + self.lift * SVector::from(*d));
        x.into()
    }

    /// Advances ζ from d_k to d_{k+1} and gives the outputs at t_k in four lanes, the fourth
    /// zero: with only three live the compiler splits the evaluation into a pair and a scalar.
    #[inline(always)]
    fn advance<const FMA: bool>(&mut self, d: &[f64; 4], next: &[f64; 4]) -> [f64; 4] {
        let zeta = &self.zeta;
        // Four accumulators quarter the chain of multiply-adds through each output, which the
        // indexing waits on.
        let mut acc = [[0.0; 4]; 4];
        for i in 0..4 {
            acc[i] = madd::<FMA, 4>(&self.output[NX + i], &[d[i]; 4], acc[i]);
            acc[i] = madd::<FMA, 4>(&self.output[NX + 4 + i], &[next[i]; 4], acc[i]);
        }
        for j in 0..NX {
            acc[j % 4] = madd::<FMA, 4>(&self.output[j], &[zeta[j]; 4], acc[j % 4]);
        }
        // The input terms first, so that only p⊙ζ + q⊙swap(ζ) lies on the chain from one step to
        // the next.
        let mut w = [0.0; ROWS];
        for (column, &di) in self.input.iter().zip(d) {
            w = madd::<FMA, ROWS>(column, &[di; ROWS], w);
        }
        let swapped = std::array::from_fn(|r| zeta[r ^ 1]);
        w = madd::<FMA, ROWS>(&self.q, &swapped, w);
        self.zeta = madd::<FMA, ROWS>(&self.p, zeta, w);
        std::array::from_fn(|r| (acc[0][r] + acc[1][r]) + (acc[2][r] + acc[3][r]))
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2,fma")]
    #[inline]
    fn advance_avx2_fma(&mut self, d: &[f64; 4], next: &[f64; 4]) -> [f64; 4] {
        self.advance::<true>(d, next)
    }
}

/// A real basis V with A V = V Λ, Λ block diagonal in 2×2 blocks: for each complex pair σ ± iω
/// with eigenvector v, the columns Re v and Im v (A Re v = σ Re v − ω Im v,
/// A Im v = ω Re v + σ Im v); then the eigenvectors of the real eigenvalues in ascending order, an
/// even number of them, two to a block. None if an eigenvalue is not finite or an eigenvector
/// cannot be found.
fn real_eigenbasis(system: &LinearSystem) -> Option<MatX> {
    let eigenvalues = crate::modes::eigenvalues(&system.state_space.a).ok()?;
    let mut reals: Vec<f64> = eigenvalues
        .iter()
        .filter(|l| l.im == 0.0)
        .map(|l| l.re)
        .collect();
    reals.sort_by(f64::total_cmp);
    let mut columns = Vec::with_capacity(NX);
    for &l in eigenvalues.iter().filter(|l| l.im > 0.0) {
        let v = eigenvector(system, l)?;
        columns.push(v.map(|c| c.re).normalize());
        columns.push(v.map(|c| c.im).normalize());
    }
    for l in reals {
        columns.push(
            eigenvector(system, Complex::from(l))?
                .map(|c| c.re)
                .normalize(),
        );
    }
    (columns.len() == NX).then(|| MatX::from_columns(&columns))
}

/// The eigenvector of A for λ, turned in the complex plane so that its real and imaginary parts
/// are orthogonal (for a real λ the imaginary part then vanishes): each part can then be scaled to
/// unit length and a pair's block is as well conditioned as its eigenvector. The start is [q; λq]
/// with q the null vector of λ²M + λC + K; two steps of inverse iteration on A − λI then bring
/// it to A's own rounding (V⁻¹AV off its blocks falls from about 1e-13 to 1e-15 of its largest
/// entry). None if A − λI has an exactly zero pivot.
fn eigenvector(system: &LinearSystem, l: Complex<f64>) -> Option<SVector<Complex<f64>, NX>> {
    let q = crate::modes::quadratic_null_vector(&system.model, l)?;
    let mut v =
        SVector::<Complex<f64>, NX>::from_fn(|r, _| if r < NQ { q[r] } else { l * q[r - NQ] });
    let shifted = system.state_space.a.map(Complex::from) - MatX::identity().map(Complex::from) * l;
    let lu = shifted.lu();
    for _ in 0..2 {
        v = lu.solve(&v)?;
        v.unscale_mut(v.norm());
    }
    // Turning v by e^{iθ} turns vᵀv (no conjugate) by e^{2iθ}; its imaginary part is
    // 2 Re v · Im v.
    let s: Complex<f64> = v.iter().map(|c| c * c).sum();
    Some(v * Complex::from_polar(1.0, -s.arg() / 2.0))
}

/// The 2×2 diagonal blocks of `t`, or None if an entry outside them exceeds [`MODAL_TOLERANCE`]
/// of the largest entry (or is not finite).
fn block_part(t: &MatX) -> Option<MatX> {
    if !t.iter().all(|v| v.is_finite()) {
        return None;
    }
    let bound = MODAL_TOLERANCE * t.abs().max();
    let mut blocks = MatX::zeros();
    for r in 0..NX {
        for c in 0..NX {
            if r / 2 == c / 2 {
                blocks[(r, c)] = t[(r, c)];
            } else if t[(r, c)].abs() > bound {
                return None;
            }
        }
    }
    Some(blocks)
}

fn has_avx2_fma() -> bool {
    #[cfg(target_arch = "x86_64")]
    {
        is_x86_feature_detected!("avx2") && is_x86_feature_detected!("fma")
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        false
    }
}

/// y + a⊙x lane by lane, the multiply-add fused when FMA.
#[inline(always)]
fn madd<const FMA: bool, const N: usize>(a: &[f64; N], x: &[f64; N], y: [f64; N]) -> [f64; N] {
    let mut out = y;
    for r in 0..N {
        out[r] = if FMA {
            a[r].mul_add(x[r], y[r])
        } else {
            y[r] + a[r] * x[r]
        };
    }
    out
}

/// x_new = Σ_j p_j z_j in two interleaved accumulators, which halves the dependency chain of
/// multiply-adds through each output.
#[inline(always)]
fn recurrence<const FMA: bool, const R: usize>(p: &[[f64; R]; COLS], z: &[f64; COLS]) -> [f64; R] {
    let mut even = [0.0; R];
    let mut odd = [0.0; R];
    for j in (0..COLS).step_by(2) {
        even = madd::<FMA, R>(&p[j], &[z[j]; R], even);
        odd = madd::<FMA, R>(&p[j + 1], &[z[j + 1]; R], odd);
    }
    std::array::from_fn(|r| even[r] + odd[r])
}

/// Largest ω·h the RK4 check uses: its global error, about T·ρ⁵h⁴/120 in units of the response,
/// is then near 1e-9 for runs of a few seconds.
const RK_OMEGA_H: f64 = 0.005;

/// Classic RK4 of ẋ = A x + B_h d(t) + B_r ḋ with d linear between samples.
pub struct RungeKuttaStepper {
    ss: StateSpace,
    substeps: usize,
    h: f64,
    x: VecX,
    reference: [f64; 4],
    d: [f64; 4],
}

impl RungeKuttaStepper {
    /// At rest in static equilibrium on a road with `heights` under the wheels. The sub-step comes
    /// from the spectral radius of A.
    pub fn new(ss: &StateSpace, dt: f64, heights: [f64; 4]) -> Self {
        let radius =
            ss.a.complex_eigenvalues()
                .iter()
                .map(|l| l.norm())
                .fold(0.0, f64::max);
        let substeps = ((dt * radius / RK_OMEGA_H).ceil() as usize).max(1);
        RungeKuttaStepper {
            ss: ss.clone(),
            substeps,
            h: dt / substeps as f64,
            x: VecX::zeros(),
            reference: heights,
            d: [0.0; 4],
        }
    }

    pub fn from_state(ss: &StateSpace, dt: f64, x: [f64; NX], heights: [f64; 4]) -> Self {
        let mut s = RungeKuttaStepper::new(ss, dt, heights);
        s.x = VecX::from(x);
        s
    }

    pub fn substeps(&self) -> usize {
        self.substeps
    }
}

impl Step for RungeKuttaStepper {
    fn step(&mut self, heights: [f64; 4]) -> &[f64; NX] {
        let start = nalgebra::Vector4::from(self.d);
        self.d = std::array::from_fn(|i| heights[i] - self.reference[i]);
        let end = nalgebra::Vector4::from(self.d);
        let rate = (end - start) / (self.h * self.substeps as f64);
        let forced = self.ss.b_rate * rate;
        let f = |t: f64, x: &VecX| self.ss.a * x + self.ss.b_height * (start + rate * t) + forced;
        let h = self.h;
        let mut x = self.x;
        for n in 0..self.substeps {
            let t = n as f64 * h;
            let k1 = f(t, &x);
            let k2 = f(t + h / 2.0, &(x + k1 * (h / 2.0)));
            let k3 = f(t + h / 2.0, &(x + k2 * (h / 2.0)));
            let k4 = f(t + h, &(x + k3 * h));
            x += (k1 + k2 * 2.0 + k3 * 2.0 + k4) * (h / 6.0);
        }
        self.x = x;
        &self.x.data.0[0]
    }
}

/// Names of the state components, for divergence reports.
fn state_name(j: usize) -> String {
    const Q: [&str; NQ] = [
        "heave", "roll", "pitch", "wheel_fl", "wheel_fr", "wheel_rl", "wheel_rr",
    ];
    if j < NQ {
        Q[j].to_string()
    } else {
        format!("{} rate", Q[j - NQ])
    }
}

/// The build's name in scenarios, reports and `simulate --engine`.
pub const NAME: &str = "analytic";

/// The build's registration: `[analytic]` in scenario files.
pub const ENTRY: Entry = Entry {
    name: NAME,
    table: Table::One,
    settings: registry::read::<AnalyticSettings>,
};

/// How the analytic build steps in a scenario (`[analytic]`).
#[derive(Debug, Clone, Copy, Default, PartialEq, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AnalyticSettings {
    #[serde(default)]
    pub integrator: Integrator,
}

impl BuildSettings for AnalyticSettings {
    fn engine(
        &self,
        _: &str,
        _: &Path,
        overrides: &Overrides,
    ) -> Result<Box<dyn Engine>, BuildError> {
        let build = Analytic::new(self.integrator);
        Ok(Box::new(match overrides.fault {
            Some(f) => build.with_fault(f),
            None => build,
        }))
    }

    fn json(&self) -> serde_json::Value {
        serde_json::json!({"integrator": format!("{:?}", self.integrator)})
    }

    fn clone_box(&self) -> Box<dyn BuildSettings> {
        Box::new(*self)
    }
}

impl Streaming for Analytic {
    fn stream(
        &self,
        vehicle: &Vehicle,
        road: &RoadUnderWheels,
        n: usize,
        sink: &mut dyn FnMut(f64, &Sample) -> bool,
    ) -> Result<Vec<crate::warning::Warning>, BuildError> {
        Analytic::stream(self, vehicle, road, n, sink)
    }
}

impl Engine for Analytic {
    fn name(&self) -> &str {
        NAME
    }

    fn streaming(&self) -> Option<&dyn Streaming> {
        Some(self)
    }

    fn run(&self, vehicle: &Vehicle, inputs: &WheelInputs) -> Result<Traces, BuildError> {
        let failed = |message: String| BuildError::Failed {
            build: self.name().to_string(),
            message,
        };
        if !(inputs.dt.is_finite() && inputs.dt > 0.0) {
            return Err(failed(format!(
                "time step must be positive and finite, got {}",
                inputs.dt
            )));
        }
        if inputs.is_empty() {
            return Err(failed("no input samples".to_string()));
        }
        for corner in Corner::ALL {
            let (h, r) = (&inputs.height[corner.index()], &inputs.rate[corner.index()]);
            if let Some(k) = (0..inputs.len()).find(|&k| !(h[k].is_finite() && r[k].is_finite())) {
                return Err(failed(format!(
                    "road input at wheel {} is not finite at t = {:.6} s",
                    corner.suffix(),
                    inputs.time(k)
                )));
            }
        }
        let mut traces = Traces::with_capacity(inputs.len());
        self.drive(
            vehicle,
            inputs.dt,
            inputs.len(),
            |k| (inputs.heights_at(k), inputs.rates_at(k)),
            |t, sample| {
                traces.push(t, sample);
                true
            },
        )?;
        traces.warn_on_lift_off();
        Ok(traces)
    }
}

impl Analytic {
    /// Runs over `n` samples of the road under the wheels without holding them: each sample's
    /// channels go to `sink` as they are computed (it returns false to stop), so memory does not
    /// grow with the run. Returns the lift-off warnings a stored run would carry.
    pub fn stream(
        &self,
        vehicle: &Vehicle,
        road: &RoadUnderWheels,
        n: usize,
        mut sink: impl FnMut(f64, &Sample) -> bool,
    ) -> Result<Vec<crate::warning::Warning>, BuildError> {
        let mut lift_off = channels::LiftOff::default();
        self.drive(
            vehicle,
            road.dt(),
            n,
            |k| road.sample(k),
            |t, sample| {
                lift_off.push(t, sample);
                sink(t, sample)
            },
        )?;
        Ok(lift_off.warnings())
    }

    /// Steps the model over `n` samples at `dt`, `at(k)` giving the road's heights and rates,
    /// handing every sample (from t = 0) to `sink` until it returns false.
    fn drive(
        &self,
        vehicle: &Vehicle,
        dt: f64,
        n: usize,
        at: impl Fn(usize) -> ([f64; 4], [f64; 4]),
        sink: impl FnMut(f64, &Sample) -> bool,
    ) -> Result<(), BuildError> {
        let at = |k| self.fed(at(k));
        let system = LinearSystem::new(vehicle, self.fault);
        let start = at(0).0;
        let outputs = OutputMap::new(&system, &system.static_state(start));
        match self.integrator {
            Integrator::Exact => {
                let disc = Discretisation::exact(&system.state_space, dt);
                self.step_all(Stepper::new(&disc, start), dt, n, at, &outputs, sink)
            }
            Integrator::RungeKutta => self.step_all(
                RungeKuttaStepper::new(&system.state_space, dt, start),
                dt,
                n,
                at,
                &outputs,
                sink,
            ),
        }
    }

    fn step_all(
        &self,
        mut stepper: impl Step,
        dt: f64,
        n: usize,
        at: impl Fn(usize) -> ([f64; 4], [f64; 4]),
        outputs: &OutputMap,
        mut sink: impl FnMut(f64, &Sample) -> bool,
    ) -> Result<(), BuildError> {
        let (start, rate0) = at(0);
        if !sink(0.0, &outputs.sample(&[0.0; NX], &[0.0; 4], &rate0)) {
            return Ok(());
        }
        for k in 1..n {
            let (h, rate) = at(k);
            let time = k as f64 * dt;
            let x = stepper.step(h);
            if let Some(j) = x.iter().position(|v| !v.is_finite()) {
                return Err(BuildError::Diverged {
                    build: self.name().to_string(),
                    time,
                    body: "chassis".to_string(),
                    quantity: format!("state {} is {}", state_name(j), x[j]),
                });
            }
            let deviation = std::array::from_fn(|i| h[i] - start[i]);
            if !sink(time, &outputs.sample(x, &deviation, &rate)) {
                return Ok(());
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_modal_check_keeps_the_blocks_and_refuses_coupling_between_them() {
        let mut t = MatX::from_fn(|r, c| {
            if r / 2 == c / 2 {
                0.9 + 0.01 * (r + c) as f64
            } else {
                0.0
            }
        });
        let blocks = block_part(&t).expect("block diagonal");
        assert_eq!(blocks, t);
        // Rounding-sized coupling is dropped; coupling above the tolerance is refused.
        t[(0, 5)] = 0.1 * MODAL_TOLERANCE;
        assert_eq!(block_part(&t).expect("within tolerance")[(0, 5)], 0.0);
        t[(0, 5)] = 10.0 * MODAL_TOLERANCE;
        assert!(block_part(&t).is_none());
        t[(0, 5)] = 0.0;
        t[(3, 3)] = f64::NAN;
        assert!(block_part(&t).is_none());
    }

    #[test]
    fn one_channel_is_that_channel_of_the_full_sample() {
        let vehicle = Vehicle::from_toml(
            include_str!("../../scenarios/vehicles/suv.toml"),
            "suv.toml",
        )
        .unwrap();
        let system = LinearSystem::new(&vehicle, None);
        let outputs = OutputMap::new(&system, &system.static_state([0.01, 0.0, -0.02, 0.005]));
        let x: [f64; NX] = std::array::from_fn(|j| (j as f64 * 0.37).sin() * 0.01);
        let (d, rate) = ([0.003, -0.002, 0.001, 0.004], [0.2, -0.1, 0.05, 0.3]);
        let all = outputs.sample(&x, &d, &rate);
        for (c, value) in all.iter().enumerate() {
            // Equal up to the order of summation.
            let one = outputs.channel(c, &x, &d, &rate);
            assert!(
                (one - value).abs() <= 1e-14 * value.abs().max(1.0),
                "{}: {one} vs {value}",
                channels::NAMES[c]
            );
        }
    }
}
