//! Per-wheel inputs at a speed: the one place where road distance becomes wheel time, so that the
//! builds cannot disagree about the rear-wheel delay.

use crate::vehicle::{Corner, Vehicle};

/// A wheel path: the left or the right side of the car.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Side {
    /// The left wheels (FL, RL), +y.
    Left,
    /// The right wheels (FR, RR), −y.
    Right,
}

impl Side {
    /// The side a corner's wheel runs on.
    pub fn of(corner: Corner) -> Side {
        if corner.is_left() {
            Side::Left
        } else {
            Side::Right
        }
    }
}

/// A road surface along two wheel paths, as a function of distance.
pub trait Road: Sync {
    /// Height of a wheel path at distance `x`, m.
    fn height(&self, side: Side, x: f64) -> f64;
    /// dz/dx at `x` (the right-hand derivative where the path has a kink).
    fn slope(&self, side: Side, x: f64) -> f64;
    /// First and last distance the road defines, m.
    fn extent(&self) -> (f64, f64);
}

/// How far behind the front axle a wheel runs along its path, m: nothing for the front wheels,
/// the wheelbase for the rear ones, which therefore see the front wheels' road (a+b)/v later.
/// The one rule of the rear-wheel delay: [`RoadUnderWheels::sample`] places the wheels on the
/// road by it, and the streamed ride indices (`indices::ride::drive`) size their ring of front
/// heights by it.
pub(crate) fn behind_front_axle(vehicle: &Vehicle, corner: Corner) -> f64 {
    if corner.is_front() {
        0.0
    } else {
        vehicle.wheelbase()
    }
}

/// Heights and rates at each wheel at the instants t_k = k·dt, k = 0 … n−1, indexed by
/// [`Corner::index`].
#[derive(Debug, Clone, PartialEq)]
pub struct WheelInputs {
    /// Time step between samples, s.
    pub dt: f64,
    /// Vehicle speed, m/s (kept for reports and external builds).
    pub speed: f64,
    /// Road height under each wheel, m.
    pub height: [Vec<f64>; 4],
    /// dz/dt of the road under each wheel (speed times slope).
    pub rate: [Vec<f64>; 4],
}

impl WheelInputs {
    /// Samples `road` under each wheel: at t = 0 the front axle is at the road's first distance
    /// and the rear axle a wheelbase behind it, so the rear wheels see the same path (a+b)/v later.
    /// Before the road's first distance the road keeps its first height (the road's own rule).
    pub fn sample(road: &dyn Road, vehicle: &Vehicle, speed: f64, dt: f64, n: usize) -> Self {
        let at = RoadUnderWheels::new(road, vehicle, speed, dt);
        let mut height: [Vec<f64>; 4] = std::array::from_fn(|_| Vec::with_capacity(n));
        let mut rate: [Vec<f64>; 4] = std::array::from_fn(|_| Vec::with_capacity(n));
        for k in 0..n {
            let (h, r) = at.sample(k);
            for i in 0..4 {
                height[i].push(h[i]);
                rate[i].push(r[i]);
            }
        }
        WheelInputs {
            dt,
            speed,
            height,
            rate,
        }
    }

    /// Number of samples.
    pub fn len(&self) -> usize {
        self.height[0].len()
    }

    /// Whether there is no sample.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The time of sample `k`, s.
    pub fn time(&self, k: usize) -> f64 {
        k as f64 * self.dt
    }

    /// The four heights at sample `k`.
    pub fn heights_at(&self, k: usize) -> [f64; 4] {
        [0, 1, 2, 3].map(|i| self.height[i][k])
    }

    pub(crate) fn rates_at(&self, k: usize) -> [f64; 4] {
        [0, 1, 2, 3].map(|i| self.rate[i][k])
    }
}

/// The road under each wheel at t_k = k·dt, computed when asked: the numbers
/// [`WheelInputs::sample`] stores, for a run streamed to a file that should not hold them.
pub struct RoadUnderWheels<'a> {
    road: &'a dyn Road,
    x0: f64,
    speed: f64,
    dt: f64,
    /// [`behind_front_axle`] of each corner, by [`Corner::index`].
    behind: [f64; 4],
}

impl<'a> RoadUnderWheels<'a> {
    /// The road under `vehicle`'s wheels at `speed` m/s, sampled every `dt` s, its front axle starting at the road's first distance.
    pub fn new(road: &'a dyn Road, vehicle: &Vehicle, speed: f64, dt: f64) -> Self {
        RoadUnderWheels {
            road,
            x0: road.extent().0,
            speed,
            dt,
            behind: Corner::ALL.map(|c| behind_front_axle(vehicle, c)),
        }
    }

    /// Time step between samples, s.
    pub fn dt(&self) -> f64 {
        self.dt
    }

    /// Heights and rates at sample `k`, by [`Corner::index`].
    pub fn sample(&self, k: usize) -> ([f64; 4], [f64; 4]) {
        let mut h = [0.0; 4];
        let mut r = [0.0; 4];
        for corner in Corner::ALL {
            let x = self.x0 + self.speed * (k as f64 * self.dt) - self.behind[corner.index()];
            let side = Side::of(corner);
            h[corner.index()] = self.road.height(side, x);
            r[corner.index()] = self.speed * self.road.slope(side, x);
        }
        (h, r)
    }
}
