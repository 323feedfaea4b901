//! The linear 7-DOF full-car ride model: mass, damping, stiffness and road-input matrices, and the
//! static equilibrium they imply. The derivation, with every sign, is in `docs/model.md`.
//!
//! Generalised coordinates q = [z, φ, θ, z_fl, z_fr, z_rl, z_rr]: body heave at the CG (up),
//! roll (positive lifts the left side), pitch (positive lowers the nose), wheel heaves (up).
//! The body point above corner i moves by rᵢ·[z, φ, θ] with rᵢ = [1, yᵢ, −xᵢ]; the suspension
//! compression is sᵢ = z_wᵢ − rᵢ·[z, φ, θ]; the tyre compression is wᵢ − z_wᵢ.
//! M q̈ + C q̇ + K q = K_w w + C_w ẇ + f_g.

use crate::parts::AntiRoll;
use crate::vehicle::{Corner, Vehicle};
use nalgebra::{SMatrix, SVector};

/// Number of generalised coordinates q (body heave, roll, pitch, four wheel heaves).
pub const NQ: usize = 7;
/// A 7×7 matrix over q.
pub type MatQ = SMatrix<f64, NQ, NQ>;
pub(crate) type MatQW = SMatrix<f64, NQ, 4>;
/// A vector over q.
pub type VecQ = SVector<f64, NQ>;

/// State x = [q; q̇].
pub const NX: usize = 2 * NQ;
pub(crate) type MatX = SMatrix<f64, NX, NX>;
pub(crate) type MatXW = SMatrix<f64, NX, 4>;
pub(crate) type VecX = SVector<f64, NX>;

/// The corners of each axle, left then right, front axle first: the order of
/// [`Vehicle::anti_roll`].
pub(crate) const AXLES: [[Corner; 2]; 2] = [
    [Corner::FrontLeft, Corner::FrontRight],
    [Corner::RearLeft, Corner::RearRight],
];

/// Each axle's bar with its track t = y_l − y_r and its corners, left then right.
fn bars(vehicle: &Vehicle) -> impl Iterator<Item = (AntiRoll, f64, [Corner; 2])> + '_ {
    vehicle
        .anti_roll()
        .into_iter()
        .zip(AXLES)
        .map(|(bar, axle)| {
            let track = vehicle.corner_y(axle[0]) - vehicle.corner_y(axle[1]);
            (bar, track, axle)
        })
}

/// Index of a corner's wheel in q.
pub fn wheel_dof(corner: Corner) -> usize {
    3 + corner.index()
}

/// The linear model's matrices in M q̈ + C q̇ + K q = K_w w + C_w ẇ + f_g.
#[derive(Debug, Clone, PartialEq)]
pub struct Model {
    /// M, kg and kg·m² over q.
    pub mass: MatQ,
    /// C, N·s/m and N·m·s/rad over q.
    pub damping: MatQ,
    /// K, N/m and N·m/rad over q.
    pub stiffness: MatQ,
    /// Generalised force per unit road height under each wheel (tyre stiffness).
    pub(crate) road_stiffness: MatQW,
    /// Generalised force per unit road rate under each wheel (tyre damping).
    pub(crate) road_damping: MatQW,
    /// Gravity as generalised forces.
    pub(crate) gravity_force: VecQ,
    /// rᵢ for each corner: the body's vertical displacement above corner i per unit [z, φ, θ].
    pub(crate) corner_arm: [[f64; 3]; 4],
}

impl Model {
    /// Assembles the matrices by Lagrange's equations from
    /// T = ½(m ż² + Ixx φ̇² + Iyy θ̇² + Σ m_uᵢ ż_wᵢ²),
    /// V = Σ ½ ksᵢ sᵢ² + ½ ktᵢ (wᵢ − z_wᵢ)², D = Σ ½ csᵢ ṡᵢ² + ½ ctᵢ (ẇᵢ − ż_wᵢ)².
    /// Because sᵢ is linear in q with the gradient gᵢ = [−rᵢ, eᵢ], each corner adds ksᵢ gᵢ gᵢᵀ
    /// to K and csᵢ gᵢ gᵢᵀ to C; each tyre adds ktᵢ (ctᵢ) on its wheel's diagonal.
    ///
    /// Each axle's anti-roll bar adds ½ (K/t²)(s_l − s_r)² to V (`parts::anti_roll`). The two
    /// corners of an axle share x and the heave arm, so s_l − s_r = z_wl − z_wr − (y_l − y_r)·φ
    /// with y_l − y_r = t: its gradient h = g_l − g_r is −t on φ, +1 on the left wheel, −1 on the
    /// right, 0 on heave and pitch, and the bar adds (K/t²) h hᵀ to K: K on (φ, φ), ∓K/t on
    /// (φ, wheel_l/r), K/t² on each wheel's diagonal and −K/t² between them. Nothing on the heave
    /// and pitch rows: in-phase bump leaves the bar unloaded.
    pub fn new(vehicle: &Vehicle) -> Model {
        let b = &vehicle.body;
        let mut mass = MatQ::zeros();
        mass[(0, 0)] = b.mass;
        mass[(1, 1)] = b.roll_inertia;
        mass[(2, 2)] = b.pitch_inertia;
        let mut damping = MatQ::zeros();
        let mut stiffness = MatQ::zeros();
        let mut road_stiffness = MatQW::zeros();
        let mut road_damping = MatQW::zeros();
        let mut gravity_force = VecQ::zeros();
        gravity_force[0] = -b.mass * vehicle.gravity;
        let mut corner_arm = [[0.0; 3]; 4];
        let mut gradient = [VecQ::zeros(); 4];
        for corner in Corner::ALL {
            let p = vehicle.corner(corner);
            let w = wheel_dof(corner);
            let arm = [1.0, vehicle.corner_y(corner), -vehicle.corner_x(corner)];
            corner_arm[corner.index()] = arm;
            let mut g = VecQ::zeros();
            g[0] = -arm[0];
            g[1] = -arm[1];
            g[2] = -arm[2];
            g[w] = 1.0;
            gradient[corner.index()] = g;
            let ggt = g * g.transpose();
            stiffness += ggt * p.spring_stiffness;
            damping += ggt * p.damping;
            stiffness[(w, w)] += p.tyre_stiffness;
            damping[(w, w)] += p.tyre_damping;
            road_stiffness[(w, corner.index())] = p.tyre_stiffness;
            road_damping[(w, corner.index())] = p.tyre_damping;
            mass[(w, w)] = p.unsprung_mass;
            gravity_force[w] = -p.unsprung_mass * vehicle.gravity;
        }
        for (bar, track, [left, right]) in bars(vehicle) {
            let h = gradient[left.index()] - gradient[right.index()];
            stiffness += h * h.transpose() * bar.wheel_rate(track);
        }
        Model {
            mass,
            damping,
            stiffness,
            road_stiffness,
            road_damping,
            gravity_force,
            corner_arm,
        }
    }

    /// M⁻¹. M is diagonal with positive entries for a validated vehicle; the general inverse is
    /// kept so that a perturbed model (fault injection) needs no special case.
    pub(crate) fn mass_inverse(&self) -> MatQ {
        self.mass
            .try_inverse()
            .expect("M is positive definite for positive masses and inertias")
    }

    /// Suspension compression at a corner for coordinates q (and, the map being linear, its rate
    /// for their rates q̇).
    pub(crate) fn suspension_compression(&self, q: &VecQ, corner: Corner) -> f64 {
        let r = self.corner_arm[corner.index()];
        q[wheel_dof(corner)] - (r[0] * q[0] + r[1] * q[1] + r[2] * q[2])
    }

    /// The static solution of K q = K_w w (+ f_g when `with_gravity`): q measured from the
    /// unloaded configuration over a zero road.
    pub fn static_solution(&self, heights: [f64; 4], with_gravity: bool) -> VecQ {
        let w = SVector::<f64, 4>::from(heights);
        let mut rhs = self.road_stiffness * w;
        if with_gravity {
            rhs += self.gravity_force;
        }
        self.stiffness
            .lu()
            .solve(&rhs)
            .expect("K is positive definite for positive spring and tyre stiffnesses")
    }
}

/// Static equilibrium under gravity on a road with the given heights under the four wheels: the
/// RIDE model's initial position. Four corner springs carry a three-DOF body, so the corner loads
/// follow from the stiffnesses (a warped road or unequal springs load the diagonals unequally).
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct StaticState {
    /// Body heave, roll and pitch from the unloaded configuration over a zero road.
    pub heave: f64,
    /// Body roll, rad (positive lifts the left side).
    pub roll: f64,
    /// Body pitch, rad (positive lowers the nose).
    pub pitch: f64,
    /// Per corner, FL, FR, RL, RR.
    pub corners: [StaticCorner; 4],
}

/// One corner of a [`StaticState`].
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct StaticCorner {
    /// Wheel heave from the unloaded configuration, m.
    pub wheel: f64,
    /// Spring compression, m (positive: compressed).
    pub(crate) spring_deflection: f64,
    /// The suspension's whole static force at the corner, N (positive: pushes the body up): the
    /// spring's ks·s plus the corner's share of its axle's bar, [`Self::bar_load`]. It is what
    /// balances the body, and what the exact builds preload their springs with: their bars start
    /// unloaded in the static pose, so a warped car's bar load must ride on the spring.
    pub spring_load: f64,
    /// The anti-roll bar's share of [`Self::spring_load`], N: (K/t²)(s_l − s_r) on the left
    /// corner and its negative on the right. Zero on a car left–right symmetric on a flat road;
    /// a warped road or unequal corner springs load it.
    pub bar_load: f64,
    /// Tyre compression, m.
    pub(crate) tyre_deflection: f64,
    /// Vertical tyre load, N.
    pub tyre_load: f64,
}

impl StaticState {
    /// Every build's static equilibrium. A uniform offset of the road is an exact rigid heave, so
    /// the solve runs on the heights taken from their mean and the mean is added back to the
    /// heave and the wheel positions: roads carry absolute elevations of hundreds of metres, which
    /// would otherwise cost digits in every deflection and load.
    pub fn solve(vehicle: &Vehicle, model: &Model, heights: [f64; 4]) -> StaticState {
        let mean = heights.iter().sum::<f64>() / 4.0;
        let heights = heights.map(|h| h - mean);
        let q = model.static_solution(heights, true);
        let compression = Corner::ALL.map(|corner| model.suspension_compression(&q, corner));
        let mut bar_load = [0.0; 4];
        for (bar, track, [left, right]) in bars(vehicle) {
            let [l, r] = [left, right].map(|c| c.index());
            [bar_load[l], bar_load[r]] = bar.forces(track, compression[l], compression[r]);
        }
        let corners = Corner::ALL.map(|corner| {
            let (i, p) = (corner.index(), vehicle.corner(corner));
            let s = compression[i];
            let tyre = heights[i] - q[wheel_dof(corner)];
            StaticCorner {
                wheel: q[wheel_dof(corner)] + mean,
                spring_deflection: s,
                spring_load: p.spring_stiffness * s + bar_load[i],
                bar_load: bar_load[i],
                tyre_deflection: tyre,
                tyre_load: p.tyre_stiffness * tyre,
            }
        });
        StaticState {
            heave: q[0] + mean,
            roll: q[1],
            pitch: q[2],
            corners,
        }
    }

    /// Total tyre load per corner, N, FL FR RL RR.
    pub fn tyre_loads(&self) -> [f64; 4] {
        self.corners.map(|c| c.tyre_load)
    }
}
