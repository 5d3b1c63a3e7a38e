//! The discrete state of the hybrid model: which friction contacts stick and which slip.
//!
//! Three contacts can stick: clutch 1, clutch 2 and the tyres' rolling resistance at
//! standstill. A slipping contact keeps its slip direction fixed between events, so that
//! the right-hand side is smooth inside every integration step (notes section 1, first
//! pitfall: evaluating `sign(s)` inside Runge–Kutta stages chatters around `s = 0`).

/// Direction of a slip or of the vehicle's motion, `+1` or `-1`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Dir {
    /// Positive slip `s > 0` (motor faster than the clutch output), or forward motion.
    Pos,
    /// Negative slip, or backward motion.
    Neg,
}

impl Dir {
    /// The opposite direction.
    #[inline]
    pub const fn opposite(self) -> Dir {
        match self {
            Dir::Pos => Dir::Neg,
            Dir::Neg => Dir::Pos,
        }
    }

    /// `+1.0` or `-1.0`.
    #[inline]
    pub const fn sign(self) -> f64 {
        match self {
            Dir::Pos => 1.0,
            Dir::Neg => -1.0,
        }
    }

    /// The direction of a non-zero value; `Pos` for zero.
    #[inline]
    pub fn of(v: f64) -> Dir {
        if v < 0.0 { Dir::Neg } else { Dir::Pos }
    }
}

/// Mode of a wet clutch.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum ClutchMode {
    /// Stuck: `s = 0` is a constraint and the clutch carries whatever torque it needs, up to
    /// its static capacity.
    Stuck,
    /// Slipping in the given direction; it transmits `c · sign`.
    Slipping(Dir),
}

impl ClutchMode {
    /// Whether the clutch is stuck.
    #[inline]
    pub const fn is_stuck(self) -> bool {
        matches!(self, ClutchMode::Stuck)
    }
}

/// Mode of the vehicle's contact with the ground.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum VehicleMode {
    /// At standstill, held by static rolling resistance (or by a tie-up of both clutches).
    Held,
    /// Rolling in the given direction; rolling resistance opposes it with its full value.
    Rolling(Dir),
}

/// The whole discrete state.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct Modes {
    /// Clutch 1 and clutch 2.
    pub clutch: [ClutchMode; 2],
    /// The vehicle.
    pub vehicle: VehicleMode,
    /// Direction of the power flow through the final drive: `Pos` from the gearbox to the
    /// wheels (efficiency `eta`), `Neg` back from the wheels (`1/eta`).
    pub flow: Dir,
    /// Compliant driveline only: the gear side of the shaft stands still (`w_g = 0`) with
    /// both clutches slipping, held by the final drive's mesh, whose torque ratio at rest may
    /// be anything between `eta` and `1/eta` (the static counterpart of the flow direction;
    /// without it the gear side would chatter between the two efficiencies at `w_g = 0`).
    /// Always `false` in the rigid driveline, where the vehicle's `Held` plays this part.
    pub gear_held: bool,
}

impl Modes {
    /// Whether both clutches stick (a tie-up, only possible at standstill).
    pub const fn tie_up(&self) -> bool {
        self.clutch[0].is_stuck() && self.clutch[1].is_stuck()
    }
}

/// The three friction contacts, in the order the mode selection visits them.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Contact {
    /// Clutch 1.
    Clutch1,
    /// Clutch 2.
    Clutch2,
    /// Tyres on the ground (rolling resistance at standstill).
    Vehicle,
}
