//! The paper controller's states, each with the data that belongs to it alone, and the
//! transitions between them.
//!
//! The selector (`paper/selector.rs`) decides a [`Transition`]; the controller applies it in
//! one place (`PaperController::apply`), with every entry action. The public phase
//! (`Phase`) is derived from the state ([`State::phase`]): a phase the paper names
//! once may be two states here (P0's release and its fast phase, P2's cross-shift and its
//! fast reduction), so that no state carries a flag that says which half it is in.

use crate::{Command, Gear, Phase, Reason};

/// Where the paper's controller is: driving or shifting as the paper has it, or reacting to
/// a fault.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) enum State {
    /// Driving and shifting: the phase selector's states.
    Normal(Normal),
    /// A fault reaction (`paper/fault.rs`).
    Reaction(Reaction),
}

/// The phase selector's states, with the data of each.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) enum Normal {
    /// Driving in gear, its clutch clamped.
    Drive,
    /// Upshift torque phase: clutch 1 brought down to its tracking capacity, still stuck.
    TorqueRelease,
    /// Upshift torque phase: the motor makes clutch 1 slip toward the torque-phase slip.
    TorqueSlip,
    /// Upshift torque phase: the handover from clutch 1 to clutch 2, led by the motor.
    TorqueHandover(Handover),
    /// Upshift inertia phase: fast reduction of clutch 2's slip.
    InertiaFast,
    /// Upshift inertia phase: the critically damped approach to `Ω_f`.
    InertiaSmooth,
    /// Upshift inertia phase: forced engagement through zero slip.
    InertiaForced(Forced),
    /// Downshift P0, first half: clutch 2 brought down to its tracking capacity.
    P0Release,
    /// Downshift P0, second half: the motor at its limit raises clutch 1's slip.
    P0Fast,
    /// Downshift P1: the critically damped approach to `Ω2,1`.
    P1FirstSmooth,
    /// Downshift P2, first half: the clutch-led cross-shift from clutch 2 to clutch 1.
    P2CrossShift(CrossShift),
    /// Downshift P2, second half: fast reduction of clutch 1's slip.
    P2Fast,
    /// Downshift P3: the critically damped approach to zero slip.
    P3SecondSmooth,
    /// Downshift P4: forced engagement through zero slip.
    P4Forced(Forced),
    /// After lock-up: the oncoming clutch raised to its clamp capacity.
    Clamp,
}

/// The fault reactions' states, with the data of each.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) enum Reaction {
    /// Driving on in one gear (`paper/limp.rs`).
    Limp(Limp),
    /// The motor torque ramped to zero in gear, from the command then.
    TorqueOff {
        /// The command in force when the reaction started.
        from: Command,
    },
    /// A controlled neutral, both capacities ramped to zero.
    Neutral {
        /// The command in force when the reaction started.
        from: Command,
    },
}

/// The upshift's motor-led handover.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct Handover {
    /// The off-going clutch's target has reached zero: it empties.
    pub emptying: bool,
    /// The off-going clutch's last target \[N·m\]: it only falls, so that a handover never
    /// loads the clutch it is emptying again.
    pub off_target_nm: f64,
}

impl Handover {
    /// At the start of the handover.
    pub const START: Handover = Handover {
        emptying: false,
        off_target_nm: f64::INFINITY,
    };
}

/// The downshift's clutch-led cross-shift.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct CrossShift {
    /// The off-going fraction `φ`, from 1 to 0.
    pub phi: f64,
    /// `φ` has reached zero: the off-going clutch empties.
    pub emptying: bool,
}

impl CrossShift {
    /// At the start of the cross-shift.
    pub const START: CrossShift = CrossShift {
        phi: 1.0,
        emptying: false,
    };
}

/// A forced engagement's slip-rate loop.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub(super) struct Forced {
    /// Integral of the loop \[rad/s³ · s\].
    pub integral: f64,
}

/// The limp reaction's own state.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct Limp {
    /// The limp gear is being engaged: the other clutch lets go, or the limp gear's slip is
    /// being brought to zero, or its clutch is being raised to the clamp after lock-up.
    pub engaging: bool,
    /// The limp gear's clutch holds although commanded open: it is still held open, until its
    /// slip shows that it lets go after all.
    pub hold_open: bool,
    /// Where the engagement of the limp gear is.
    pub engage: Engage,
}

/// The limp gear's engagement, with the laws of a shift's inertia phase (`paper/limp.rs`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) enum Engage {
    /// The fast phase: the motor at the shift's minimum torque, the clutch alone brings the
    /// slip down, until the paper's trigger `s + 2 theta_m ṡ <= Ω0`.
    Fast,
    /// The critically damped approach to `Ω_f`.
    Smooth,
    /// Below `Ω_f`: the forced phase's slip-rate loop holds `ṡ = Γ2,2` through zero.
    Forced(Forced),
    /// Locked up at this time \[s\]: the clutch is raised to its clamp as after a shift's
    /// lock-up.
    Clamp(f64),
}

/// A change of state, as the selector or a fault reaction decides it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) enum Transition {
    /// A shift starts in this state; the drag check keeps the resistance estimate and the
    /// demand at its request.
    Start {
        /// The shift's first state.
        to: Normal,
        /// The resistance estimate at the request \[N·m\].
        load_nm: f64,
        /// The demand at the request \[N·m\].
        demand_nm: f64,
    },
    /// The shift goes on in this state. Into [`Normal::Clamp`]: lock-up seen, and the oncoming
    /// gear carries the drive from now on.
    Next(Normal),
    /// The shift is given up for `reason`, in this state (drive in the off-going gear, or the
    /// clamp after the handover); the gear is held `RETRY_HOLD_S` before
    /// the next try.
    Abort {
        /// Where the shift ends.
        to: Normal,
        /// Why.
        reason: Reason,
    },
    /// A fault reaction starts in this state, the machine in `gear`.
    React {
        /// The reaction.
        to: Reaction,
        /// The gear it acts in.
        gear: Gear,
    },
    /// Drive in `gear` again after another controller has commanded the machine (the
    /// interrupted shift of `AutoShift`).
    Resume(Gear),
}

impl State {
    /// The public phase of this state.
    pub const fn phase(&self) -> Phase {
        match self {
            State::Normal(n) => n.phase(),
            State::Reaction(Reaction::Limp(_)) => Phase::FaultLimp,
            State::Reaction(Reaction::TorqueOff { .. }) => Phase::FaultTorqueOff,
            State::Reaction(Reaction::Neutral { .. }) => Phase::FaultNeutral,
        }
    }

    /// The state is this normal one.
    pub fn is(&self, n: Normal) -> bool {
        *self == State::Normal(n)
    }

    /// The present shift has handed the torque over to the oncoming clutch (the lock-up clamp
    /// not counted).
    pub const fn after_handover(&self) -> bool {
        matches!(self, State::Normal(n) if n.after_handover())
    }

    /// Both clutches slip by design: the monitor's response check applies.
    pub const fn slipping_by_design(&self) -> bool {
        matches!(self, State::Normal(n) if n.slipping_by_design())
    }

    /// The engaged gear's clutch is clamped.
    pub const fn clamped(&self) -> bool {
        match self {
            State::Normal(Normal::Drive) | State::Reaction(Reaction::TorqueOff { .. }) => true,
            State::Reaction(Reaction::Limp(l)) => !l.engaging,
            _ => false,
        }
    }

    /// A fault reaction that takes the drive torque away: the service brake stops the machine.
    pub const fn safe_stop(&self) -> bool {
        matches!(
            self,
            State::Reaction(Reaction::TorqueOff { .. } | Reaction::Neutral { .. })
        )
    }
}

impl Normal {
    /// The public phase of this state.
    pub const fn phase(&self) -> Phase {
        match self {
            Normal::Drive => Phase::Drive,
            Normal::TorqueRelease => Phase::TorqueRelease,
            Normal::TorqueSlip => Phase::TorqueSlip,
            Normal::TorqueHandover(_) => Phase::TorqueHandover,
            Normal::InertiaFast => Phase::InertiaFast,
            Normal::InertiaSmooth => Phase::InertiaSmooth,
            Normal::InertiaForced(_) => Phase::InertiaForced,
            Normal::P0Release | Normal::P0Fast => Phase::P0FirstFast,
            Normal::P1FirstSmooth => Phase::P1FirstSmooth,
            Normal::P2CrossShift(_) | Normal::P2Fast => Phase::P2SecondFast,
            Normal::P3SecondSmooth => Phase::P3SecondSmooth,
            Normal::P4Forced(_) => Phase::P4Forced,
            Normal::Clamp => Phase::Clamp,
        }
    }

    /// A shift is under way: neither drive nor the clamp after it.
    pub const fn in_shift(&self) -> bool {
        !matches!(self, Normal::Drive | Normal::Clamp)
    }

    /// See [`State::after_handover`].
    pub const fn after_handover(&self) -> bool {
        matches!(
            self,
            Normal::InertiaFast
                | Normal::InertiaSmooth
                | Normal::InertiaForced(_)
                | Normal::P2Fast
                | Normal::P3SecondSmooth
                | Normal::P4Forced(_)
        )
    }

    /// See [`State::slipping_by_design`].
    pub const fn slipping_by_design(&self) -> bool {
        matches!(
            self,
            Normal::TorqueHandover(_)
                | Normal::InertiaFast
                | Normal::InertiaSmooth
                | Normal::InertiaForced(_)
                | Normal::P0Fast
                | Normal::P1FirstSmooth
                | Normal::P2CrossShift(_)
                | Normal::P2Fast
                | Normal::P3SecondSmooth
                | Normal::P4Forced(_)
        )
    }
}
