//! Tolerances: what a scenario may set per channel, how each is checked, and the limits they
//! resolve to with the defaults derived from the multibody substep (docs/metrics.md).

use crate::channels::Quantity;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// The allowance, as an NRMSE, for a build whose numerical error on the car at hand nobody
/// measured: an external build without `step` and an FMU. 0.03/(2√2), an amplitude error of 3 %
/// ([`error_budget`]). Builds that solve their equations to rounding (analytic, nonlinear) carry
/// none, an external build with `step` its first-order bound ([`first_order_error`]), and the
/// multibody build its error measured over the shipped scenarios and random cars with a margin
/// (`MultibodySettings::numerical_error`), 14 times below this at its defaults.
pub const UNMEASURED_ERROR: f64 = 0.03 / (2.0 * std::f64::consts::SQRT_2);
/// Slowest-decaying mode frequency that a channel can be dominated by: wheel hop, 12 Hz.
pub(crate) const OMEGA_MAX: f64 = 2.0 * std::f64::consts::PI * 12.0;
/// Lightest modal damping ratio of a passenger car's body and wheel-hop modes.
pub(crate) const ZETA_MIN: f64 = 0.25;
/// Default half-width of the cross-correlation lag search: half a wheel-hop period at 12 Hz, so
/// the search cannot jump to a neighbouring wheel-hop cycle.
const DEFAULT_LAG_WINDOW: f64 = 0.04;
/// Declares [`ChannelTolerances`] from one list of its fields, each with the rule its value must
/// keep, so that the struct, its validation and its merging cannot disagree on the fields.
macro_rules! channel_tolerances {
    ($(#[$meta:meta])* pub struct $name:ident {
        $($(#[doc = $doc:literal])+ $field:ident: $rule:ident,)+
    }) => {
        $(#[$meta])*
        #[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
        #[serde(deny_unknown_fields)]
        pub struct $name {
            $($(#[doc = $doc])+ pub $field: Option<f64>,)+
        }

        impl $name {
            /// Every field: its name, its value and the rule the value must keep.
            fn fields(&self) -> Vec<(&'static str, Option<f64>, Rule)> {
                vec![$((stringify!($field), self.$field, Rule::$rule)),+]
            }

            /// Fields set here win over those of `base`.
            fn over(&self, base: &$name) -> $name {
                $name { $($field: self.$field.or(base.$field)),+ }
            }
        }
    };
}

channel_tolerances! {
    /// Tolerances for one channel, every field optional; the defaults and their reasoning are in
    /// docs/metrics.md and [`Tolerances::resolve`]. In TOML, `[all]` sets fields for every channel
    /// and `[channels.roll]` for one (nested under whatever table holds the tolerances).
    pub struct ChannelTolerances {
        /// Absolute floor in channel units for the NRMSE normaliser, the peak-error normaliser and
        /// the tube's absolute half-height. A reference whose range stays within it is a zero
        /// channel (zero by symmetry, say), judged only by the candidate staying within it too.
        floor: NonNegative,
        /// Largest NRMSE (RMSE over the reference range).
        nrmse: NonNegative,
        /// Largest absolute error in channel units.
        max_abs_error: NonNegative,
        /// Largest error at the reference peak, relative to the peak magnitude.
        peak_error: NonNegative,
        /// Largest |peak time shift| in seconds.
        peak_time_shift: NonNegative,
        /// Smallest Pearson correlation.
        correlation: Correlation,
        /// Largest |cross-correlation lag| in seconds.
        lag: NonNegative,
        /// Half-width of the lag search in seconds.
        lag_window: Positive,
        /// Tube half-height relative to the reference range.
        tube_rel: NonNegative,
        /// Tube half-height added in channel units.
        tube_abs: NonNegative,
        /// Tube widening in time, seconds each side.
        tube_slack: NonNegative,
        /// Largest fraction of candidate samples outside the tube.
        tube_max_outside: Fraction,
    }
}

/// What a tolerance value must be, in the order [`ChannelTolerances::check`] applies the rules,
/// so that of two bad values the same one is always reported.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Rule {
    NonNegative,
    Positive,
    Correlation,
    Fraction,
}

impl Rule {
    const ALL: [Rule; 4] = [
        Rule::NonNegative,
        Rule::Positive,
        Rule::Correlation,
        Rule::Fraction,
    ];

    fn holds(self, v: f64) -> bool {
        match self {
            Rule::NonNegative => v.is_finite() && v >= 0.0,
            Rule::Positive => v.is_finite() && v > 0.0,
            Rule::Correlation => (-1.0..=1.0).contains(&v),
            Rule::Fraction => (0.0..=1.0).contains(&v),
        }
    }

    fn text(self) -> &'static str {
        match self {
            Rule::NonNegative => "must be finite and >= 0",
            Rule::Positive => "must be finite and > 0",
            Rule::Correlation => "must lie in [-1, 1]",
            Rule::Fraction => "must lie in [0, 1]",
        }
    }
}

/// Tolerances of a comparison: `all` applies to every channel, `channels` overrides field by
/// field for a named channel.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Tolerances {
    /// Fields for every channel (`[all]`).
    #[serde(default)]
    pub all: ChannelTolerances,
    /// Per-channel fields by channel name (`[channels.NAME]`), each winning over `all`.
    #[serde(default)]
    pub channels: BTreeMap<String, ChannelTolerances>,
}

/// A tolerance that cannot be used, named by its path in the tolerance table.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ToleranceError {
    /// A value that breaks its field's rule.
    #[error("tolerances.{field}: {rule}, got {value}")]
    Invalid {
        /// The field's path under `tolerances.` (`all.nrmse`, `channels.roll.lag`, …).
        field: String,
        /// The rule broken (`must be finite and >= 0`, …).
        rule: &'static str,
        /// The value given.
        value: f64,
    },
    /// A `[channels.NAME]` table for a channel the comparison does not have (the name given).
    #[error("tolerances.channels.{0}: no such channel in this comparison")]
    UnknownChannel(String),
}

impl ChannelTolerances {
    fn check(&self, path: &str) -> Result<(), ToleranceError> {
        let fields = self.fields();
        for rule in Rule::ALL {
            for &(name, value, _) in fields.iter().filter(|f| f.2 == rule) {
                if let Some(v) = value.filter(|&v| !rule.holds(v)) {
                    return Err(ToleranceError::Invalid {
                        field: format!("{path}.{name}"),
                        rule: rule.text(),
                        value: v,
                    });
                }
            }
        }
        Ok(())
    }
}

impl Tolerances {
    /// Checks every value and that every overridden channel is one of `channels`.
    pub fn check(&self, channels: &[&str]) -> Result<(), ToleranceError> {
        self.all.check("all")?;
        for (name, tol) in &self.channels {
            if !channels.contains(&name.as_str()) {
                return Err(ToleranceError::UnknownChannel(name.clone()));
            }
            tol.check(&format!("channels.{name}"))?;
        }
        Ok(())
    }

    /// The limits for `channel` given the coarsest numerical step `h_sub` (0 when neither build
    /// has one), the two builds' numerical error `numerical_error` (an NRMSE, the sum of each
    /// build's `BuildSettings::numerical_error`) and the reference output step `dt_out`, s: those
    /// of a pair with no geometric floor ([`Budget::numerical`]).
    pub fn resolve(&self, channel: &str, h_sub: f64, numerical_error: f64, dt_out: f64) -> Limits {
        self.resolve_budget(channel, &Budget::numerical(h_sub, numerical_error), dt_out)
    }

    /// The limits for `channel` of a pair of builds with error budget `budget`, the reference
    /// output step `dt_out` in seconds.
    pub fn resolve_budget(&self, channel: &str, budget: &Budget, dt_out: f64) -> Limits {
        let tol = match self.channels.get(channel) {
            Some(own) => own.over(&self.all),
            None => self.all.clone(),
        };
        let (epsilon, h_sub) = (budget.epsilon(channel), budget.h_sub);
        let floor = tol
            .floor
            .unwrap_or_else(|| default_floor(channel).max(budget.second_order_floor(channel)));
        let lag = tol.lag.unwrap_or(dt_out + h_sub / (2.0 * ZETA_MIN));
        Limits {
            floor,
            nrmse: Some(
                tol.nrmse
                    .unwrap_or(epsilon / (2.0 * std::f64::consts::SQRT_2)),
            ),
            max_abs_error: tol.max_abs_error,
            peak_error: Some(tol.peak_error.unwrap_or(epsilon)),
            peak_time_shift: tol.peak_time_shift,
            correlation: tol.correlation,
            correlation_from_nrmse: tol.correlation.is_none(),
            lag: Some(lag),
            lag_window: tol.lag_window.unwrap_or(DEFAULT_LAG_WINDOW.max(4.0 * lag)),
            tube_rel: tol.tube_rel.unwrap_or(epsilon / 2.0),
            tube_abs: tol.tube_abs.unwrap_or(floor),
            tube_slack: tol.tube_slack.unwrap_or(dt_out),
            tube_max_outside: Some(tol.tube_max_outside.unwrap_or(0.0)),
        }
    }
}

/// Relative amplitude error budget ε of a comparison whose builds have the numerical error
/// `numerical_error` (an NRMSE): the amplitude error 2√2·NRMSE that gives that NRMSE on a sine,
/// so that the default NRMSE limit ε/(2√2) is `numerical_error` itself. Derivation in
/// docs/metrics.md.
pub fn error_budget(numerical_error: f64) -> f64 {
    2.0 * std::f64::consts::SQRT_2 * numerical_error
}

/// The NRMSE an implicit first-order integrator at `step` may show, from theory alone (a build
/// that declares a step but whose error nobody measured): its numerical damping ratio ω·h/2
/// changes a mode's response by at most Δζ/ζ, worst at resonance, an amplitude error
/// ω_max/(2ζ_min)·h and an NRMSE of that over 2√2. Derivation in docs/metrics.md.
pub fn first_order_error(step: f64) -> f64 {
    OMEGA_MAX / (2.0 * ZETA_MIN) * step / (2.0 * std::f64::consts::SQRT_2)
}

/// The measured geometric ratio per radian of body rotation, per channel quantity: the largest
/// relative error any default limit needs (2√2·NRMSE, the peak error, the tube's) between the
/// linear model and the nonlinear build (finite rotations, the same car), divided by the
/// nonlinear build's peak |roll| or |pitch|, rad, over the shipped scenarios and 80 seeded random
/// cars (docs/metrics.md, "Each pair's budget", the table and how it was measured). The error is
/// second order in the motion (a rotation φ moves a corner by r·φ²/2 on top of the linear r·φ), so
/// relative to the first-order response it grows as φ. A channel outside the naming convention
/// gets the largest ratio.
pub fn geometric_per_radian(quantity: Option<Quantity>) -> f64 {
    match quantity {
        // Each the measured largest (shipped; random cars), rounded up to two digits.
        // 0.092; 0.31 (a random car's 8 Hz in-phase sine, NRMSE).
        Some(Quantity::Heave) => 0.32,
        // 0.056 (the 1 Hz in-phase sine, peak error); 0.005.
        Some(Quantity::HeaveAcc) => 0.057,
        // 0.19 (the 8 Hz anti-phase sine, peak error); 0.22 (a random car's left bump, peak).
        Some(Quantity::Roll) => 0.22,
        // 0.184 (the 8 Hz anti-phase sine, peak error); 0.069.
        Some(Quantity::RollAcc) => 0.19,
        // 0.95; 2.26 (a random car's 8 Hz in-phase sine, NRMSE): at 8 Hz the two axles' pitch
        // inputs nearly cancel for some wheelbases, and the pitch left is small beside θ.
        Some(Quantity::Pitch) | None => 2.3,
        // 0.169; 0.194 (the same car, peak error).
        Some(Quantity::PitchAcc) => 0.20,
        // 0.058; 0.142 (a random car's left bump, peak error).
        Some(Quantity::Wheel) => 0.15,
        // 0.118; 0.205 (a random car's left bump, peak error).
        Some(Quantity::Susp) => 0.21,
        // 0.080 (the SUV's small roll sine, NRMSE); 0.074.
        Some(Quantity::Tyre) => 0.081,
    }
}
/// The geometric floor enters a pair's budget this many times over: the measured bound is a
/// largest value over shipped roads and random cars, and a new road or car may move it.
pub const GEOMETRIC_MARGIN: f64 = 2.0;
/// The largest a mode with damping ratio ζ = [`ZETA_MIN`] overshoots the static response to a
/// force that never changes sign: its impulse response e^(−ζωt)·sin(ω_d t)/ω_d has lobes whose
/// areas fall by q = e^(−πζ/√(1−ζ²)) = 0.444 from one to the next, so its positive area is
/// 1/(1 − q) = 1.80 times the static gain (docs/metrics.md, "The second-order heave").
const OVERSHOOT_DISPLACEMENT: f64 = 1.80;
/// The same for the mode's acceleration: ẍ = f − (2ζω·ẋ + ω²·x), whose response to f ≥ 0 peaks at
/// 1.91 times f (the positive area of the impulse response of (2ζωs + ω²)/(s² + 2ζωs + ω²) at
/// ζ = 0.25, integrated numerically; the unit test below integrates it again).
const OVERSHOOT_ACCELERATION: f64 = 1.91;

/// What finite rotations give a car that the linear model, whose springs stay vertical, has not
/// (docs/metrics.md, "The second-order heave"): a body tilted by φ and θ carries only
/// cos φ·cos θ of its weight along its springs (the rest goes to the wheels' guides, and the tyres
/// still carry it all), so each spring extends by Δ = 1 − cos φ·cos θ times its static deflection.
/// On an anti-phase road it is the whole heave and pitch there are.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct SecondOrder {
    /// The CG's rise, m: Δ·(b·δ_f + a·δ_r)/(a + b), the axles' static spring deflections δ_f and
    /// δ_r weighted by the CG's place between them (a, b from the CG to the front and rear axle).
    pub heave: f64,
    /// The body's acceleration of the same, m/s²: g·Δ, the weight the springs let go of per unit
    /// mass.
    pub heave_acc: f64,
    /// The pitch, rad: Δ·|δ_f − δ_r|/(a + b), the two axles extending by different amounts.
    pub pitch: f64,
}

/// The terms a pair of builds' default limits are sized for (docs/metrics.md, "Error budget").
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Budget {
    /// The peak body rotation θ, rad (peak |roll| or |pitch|) of the build with finite rotations
    /// when the other is the linear model; 0 between two builds that both have them or both lack
    /// them. Each channel's geometric floor is [`geometric_per_radian`] times this.
    pub rotation: f64,
    /// What finite rotations add where the linear model has none, at the run's largest tilt
    /// (zero when `rotation` is).
    pub second_order: SecondOrder,
    /// The builds' numerical error as a relative amplitude error: [`error_budget`] of the sum of
    /// the two builds' measured numerical errors (NRMSE).
    pub numerical: f64,
    /// The coarsest step of the two builds, s (0 for two exact builds): the lag limit widens by
    /// the numerical phase lag it adds.
    pub h_sub: f64,
}

impl Budget {
    /// A pair with no geometric floor whose builds' numerical errors sum to `numerical_error`
    /// (an NRMSE), the coarser stepping at `h_sub`.
    pub fn numerical(h_sub: f64, numerical_error: f64) -> Budget {
        Budget {
            numerical: error_budget(numerical_error),
            h_sub,
            ..Budget::default()
        }
    }

    /// The relative amplitude error the pair may show in `channel`: its quantity's geometric
    /// floor with its margin plus the numerical term (which carries its own).
    pub fn epsilon(&self, channel: &str) -> f64 {
        GEOMETRIC_MARGIN * geometric_per_radian(Quantity::of(channel)) * self.rotation
            + self.numerical
    }

    /// The absolute floor the second-order motion ([`SecondOrder`]) needs in `channel`, channel
    /// units: the largest the body's heave or pitch mode (damping ratio at least [`ZETA_MIN`]) can
    /// make of its static value, with the margin; 0 for the channels it does not enter.
    pub fn second_order_floor(&self, channel: &str) -> f64 {
        let s = &self.second_order;
        GEOMETRIC_MARGIN
            * match Quantity::of(channel) {
                Some(Quantity::Heave) => OVERSHOOT_DISPLACEMENT * s.heave,
                Some(Quantity::HeaveAcc) => OVERSHOOT_ACCELERATION * s.heave_acc,
                Some(Quantity::Pitch) => OVERSHOOT_DISPLACEMENT * s.pitch,
                _ => 0.0,
            }
    }
}

/// Default absolute floor for a channel, chosen by its quantity ([`Quantity::of`]). The floor is
/// about a thousandth of the response to a 10 mm road input, so it only matters for channels that
/// are zero by symmetry.
pub fn default_floor(channel: &str) -> f64 {
    match Quantity::of(channel) {
        // m and rad: a 10 mm input moves the body ~10 mm and rolls it ~7 mrad on a 1.5 m track.
        Some(
            Quantity::Heave | Quantity::Wheel | Quantity::Susp | Quantity::Roll | Quantity::Pitch,
        ) => 1e-5,
        // m/s² and rad/s²: a 10 mm bump at road speed accelerates the body by ~1 m/s².
        Some(Quantity::HeaveAcc | Quantity::RollAcc | Quantity::PitchAcc) => 1e-3,
        // N: a 10 mm tyre deflection changes the load by ~2 kN.
        Some(Quantity::Tyre) => 1.0,
        // Unknown quantity: only guards the division.
        None => 1e-12,
    }
}

/// The resolved limits of one channel; `None` is a check that is not made.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Limits {
    /// Absolute floor in channel units for the normalisers and the tube.
    pub floor: f64,
    /// Largest NRMSE.
    pub nrmse: Option<f64>,
    /// Largest absolute error, channel units.
    pub max_abs_error: Option<f64>,
    /// Largest error at the reference peak, relative to the peak.
    pub peak_error: Option<f64>,
    /// Largest |peak time shift|, s.
    pub peak_time_shift: Option<f64>,
    /// Smallest Pearson correlation. By default ([`Limits::correlation_from_nrmse`]) it is set
    /// once the reference is measured ([`Limits::measured`]), and is `None` before.
    pub correlation: Option<f64>,
    /// The correlation limit is the lowest correlation an error within the NRMSE limit can give
    /// on this reference ([`Limits::measured`]), not a value the tolerances set.
    #[serde(default)]
    pub correlation_from_nrmse: bool,
    /// Largest |cross-correlation lag|, s.
    pub lag: Option<f64>,
    /// Half-width of the lag search, s.
    pub lag_window: f64,
    /// Tube half-height relative to the reference range.
    pub tube_rel: f64,
    /// Tube half-height added in channel units.
    pub tube_abs: f64,
    /// Tube widening in time, s each side.
    pub tube_slack: f64,
    /// Largest fraction of candidate samples outside the tube.
    pub tube_max_outside: Option<f64>,
}

/// How far below 1 the Pearson correlation of two series equal to rounding may fall: its sums
/// round at each of n terms (7e-16 measured on an exact pair of 3000 samples, the analytic build
/// against its own exported FMU). A default correlation limit is at most 1 minus this, so that a
/// tight NRMSE (1e-9 there, a limit of 1 − 1e-17) does not judge rounding.
const CORRELATION_ROUNDING: f64 = 1e-12;

impl Limits {
    /// The limits with the default correlation limit sized by the measured reference: the RMS
    /// error the NRMSE limit allows, r = nrmse · normaliser, on a reference of standard
    /// deviation σ. The correlation is the cosine of the angle between the centred reference and
    /// the centred candidate, which differ by the centred error, of RMS at most r: the angle is
    /// at most arcsin(r/σ), so no error within the NRMSE limit gives a correlation below
    /// √(1 − r²/σ²) (−1, any, when σ ≤ r ≠ 0; at most 1 − [`CORRELATION_ROUNDING`]). On a sine
    /// of amplitude A (σ = A/√2, range 2A) that is √(1 − ε²) ≈ 1 − ε²/2; on a transient, whose σ
    /// is far below its range/(2√2), it is what the NRMSE limit allows there, where a limit sized
    /// for a sine needed up to 11 times the multibody build's NRMSE (a random car's left bump,
    /// docs/metrics.md).
    pub fn measured(&self, metrics: &super::Metrics) -> Limits {
        let mut limits = self.clone();
        if let (true, Some(nrmse)) = (self.correlation_from_nrmse, self.nrmse) {
            let (rms, sigma) = (nrmse * metrics.normaliser, metrics.reference_std);
            limits.correlation = Some(if rms < sigma || rms == 0.0 {
                (1.0 - (rms / sigma).powi(2))
                    .sqrt()
                    .min(1.0 - CORRELATION_ROUNDING)
            } else {
                -1.0
            });
        }
        limits
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The positive area of an impulse response sampled finely over forty periods.
    fn positive_area(response: impl Fn(f64) -> f64) -> f64 {
        let dt = 1e-4;
        (0..2_500_000)
            .map(|k| response(k as f64 * dt).max(0.0) * dt)
            .sum()
    }

    /// The overshoot factors against the impulse responses of a unit mode (ω = 1) at ζ_min,
    /// integrated numerically: the displacement's also against its closed form 1/(1 − q).
    #[test]
    fn the_overshoot_factors_are_the_positive_areas_of_the_mode_s_impulse_responses() {
        let z = ZETA_MIN;
        let wd = (1.0 - z * z).sqrt();
        let h = |t: f64| (-z * t).exp() * (wd * t).sin() / wd;
        let dh = |t: f64| (-z * t).exp() * ((wd * t).cos() - z * (wd * t).sin() / wd);
        let q = (-std::f64::consts::PI * z / wd).exp();
        let displacement = positive_area(h);
        assert!(
            (displacement - 1.0 / (1.0 - q)).abs() < 1e-3,
            "{displacement}"
        );
        assert!((OVERSHOOT_DISPLACEMENT - displacement).abs() < 5e-3);
        let acceleration = positive_area(|t| h(t) + 2.0 * z * dh(t));
        assert!(
            (OVERSHOOT_ACCELERATION - acceleration).abs() < 5e-3,
            "{acceleration}"
        );
    }
}
