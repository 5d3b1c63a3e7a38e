//! What a controller reports besides its commands: the phase, the reason, the shift
//! management's decision, as enums with a short name for traces and a code for the C ABI and
//! the FMUs.

use crate::Gear;

macro_rules! named_enum {
    ($(#[$m:meta])* $name:ident { $( $(#[$vm:meta])* $v:ident => $s:literal, )* }) => {
        $(#[$m])*
        #[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
        pub enum $name { $( $(#[$vm])* $v, )* }
        impl $name {
            /// Every value, in declaration order.
            pub const ALL: &'static [$name] = &[$($name::$v),*];
            /// Short name used in traces and reports.
            pub const fn name(self) -> &'static str {
                match self { $( $name::$v => $s, )* }
            }
            /// Integer code (the declaration index), for FFI and FMI.
            pub const fn code(self) -> u32 {
                self as u32
            }
        }
    };
}

named_enum! {
    /// Phase of a controller, as its phase selector names it: the public vocabulary of traces,
    /// the C ABI and the FMUs. Each controller has a private state machine of its own and maps
    /// its states onto these phases:
    ///
    /// | controller | phases it enters |
    /// | --- | --- |
    /// | `PaperController` | `Drive`, the upshift's `Torque*` and `Inertia*`, the downshift's `P0`–`P4`, `Clamp`, the fault reactions `Fault*`; `Safe` for a non-finite demand |
    /// | `OpenLoop` | `Drive`, `Overlap`, `Sync`, `Clamp`; `Safe` |
    /// | `HoldGear` | `Drive`; `Safe` |
    /// | `Interrupted` (inside `AutoShift`) | `Interrupt*` |
    /// | `AutoShift` | the paper controller's and the interrupted shift's, and `FaultNeutral` of its own |
    Phase {
        /// Driving in gear, one clutch clamped.
        Drive => "drive",
        /// Upshift torque phase: the off-going clutch is brought down to its tracking capacity.
        TorqueRelease => "torque-release",
        /// Upshift torque phase: the motor makes the off-going clutch slip a little.
        TorqueSlip => "torque-slip",
        /// Upshift torque phase: the torque is handed over from the off-going to the oncoming clutch.
        TorqueHandover => "torque-handover",
        /// Upshift inertia phase: fast reduction of the oncoming clutch's slip.
        InertiaFast => "inertia-fast",
        /// Upshift inertia phase: controlled (critically damped) reduction of the slip.
        InertiaSmooth => "inertia-smooth",
        /// Upshift inertia phase: forced engagement through zero slip.
        InertiaForced => "inertia-forced",
        /// Downshift P0, first fast phase: the motor speeds up toward the low gear.
        P0FirstFast => "p0-first-fast",
        /// Downshift P1, first smooth phase: critically damped approach to a small positive slip.
        P1FirstSmooth => "p1-first-smooth",
        /// Downshift P2, second fast phase: cross-shift, then fast reduction of the slip.
        P2SecondFast => "p2-second-fast",
        /// Downshift P3, second smooth phase: critically damped approach to zero slip.
        P3SecondSmooth => "p3-second-smooth",
        /// Downshift P4, forcibly engaged phase.
        P4Forced => "p4-forced",
        /// After lock-up: the oncoming clutch is raised to its clamp capacity.
        Clamp => "lockup-clamp",
        /// Open-loop baseline: overlapping capacity ramps.
        Overlap => "overlap",
        /// Open-loop baseline: synchronisation by clutch overpressure.
        Sync => "sync",
        /// Inputs implausible: the controller holds a safe output.
        Safe => "safe",
        /// Interrupted shift: the drive torque is ramped down in the off-going gear.
        InterruptRampDown => "int-ramp-down",
        /// Interrupted shift: the off-going clutch is opened; no clutch carries torque.
        InterruptOpen => "int-open",
        /// Interrupted shift: the motor alone synchronises with the oncoming gear.
        InterruptSync => "int-sync",
        /// Interrupted shift: the oncoming clutch engages at (nearly) zero slip.
        InterruptEngage => "int-engage",
        /// Interrupted shift: the drive torque is ramped back up in the oncoming gear.
        InterruptRampUp => "int-ramp-up",
        /// Fault reaction: one speed sensor lost; driving on in gear on the other, no shifts.
        FaultLimp => "fault-limp",
        /// Fault reaction: the speeds disagree with the clamped gear; the torque ramped to zero
        /// in gear.
        FaultTorqueOff => "fault-torque-off",
        /// Fault reaction: a controlled neutral, motor torque and both clutches to zero.
        FaultNeutral => "fault-neutral",
    }
}

named_enum! {
    /// The kind of gear change under way.
    ShiftKind {
        /// No shift: driving in gear.
        None => "",
        /// Power shift (the paper's controller): traction kept, friction paid.
        Power => "power",
        /// Interrupted shift: traction given up, almost no friction.
        Interrupted => "interrupted",
    }
}

named_enum! {
    /// Why the shift manager chose a gear, or kept the present one.
    Decision {
        /// Nothing decided at this sample.
        None => "",
        /// Upshift: the speed passed the upshift threshold and gear 2 can carry the demand.
        UpshiftSpeed => "upshift-speed",
        /// Upshift: gear 1 has brought the motor close to its speed limit.
        UpshiftMotorSpeed => "upshift-motor-speed-limit",
        /// Downshift: the speed fell below the downshift threshold.
        DownshiftSpeed => "downshift-speed",
        /// Downshift: the demand exceeds what gear 2 can deliver (kick-down).
        DownshiftKickdown => "downshift-kickdown",
        /// A gear was requested from outside (the demand's target gear).
        Requested => "requested",
        /// A shift is wanted but the minimum dwell time in gear has not passed.
        HeldDwell => "held-dwell",
        /// A downshift is wanted but the low gear would take the motor above its speed limit.
        HeldOverspeed => "held-motor-speed-limit",
        /// A shift was refused by the controller that was to make it; the manager waits a
        /// dwell time before it asks again.
        Refused => "refused",
        /// The machine rolls back: no upshift.
        HeldRollingBack => "held-rolling-back",
        /// Gear 1 at its speed limit, but gear 2 could not hold the speed against the
        /// resistance: gear 1 is held at its governed top speed.
        HeldGearTwoTooWeak => "held-gear-2-too-weak",
        /// Braking downhill: an interruption would take the only brake away.
        HeldBrakingDownhill => "held-braking-downhill",
        /// A shift is wanted, but the gear it would go into cannot carry the demand at this
        /// speed (`control::feasibility`: its motor torque or power, its clutch or the motor's
        /// speed limit), and the driver did not ask for it.
        HeldTargetCannotCarry => "held-target-gear-cannot-carry",
    }
}

named_enum! {
    /// Why the shift manager chose the kind of shift.
    KindReason {
        /// No shift chosen at this sample.
        None => "",
        /// Power shift: uphill at low speed, where an interruption would let the machine roll
        /// back (the paper's rule).
        UphillLowSpeed => "uphill-low-speed",
        /// Power shift: the machine would stop during an interruption of traction.
        WouldStop => "would-stop-during-interruption",
        /// Power shift: the resistance has not been estimated yet (the start of a run), and a
        /// power shift cannot let the machine roll back.
        NoEstimate => "no-resistance-estimate-yet",
        /// Interrupted shift: the grade is below the power-shift threshold.
        Flat => "grade-below-threshold",
        /// Interrupted shift: the speed is above the power-shift threshold.
        Fast => "speed-above-threshold",
        /// Interrupted shift: no positive drive torque is asked, so there is no traction to keep.
        NoTraction => "no-traction-demanded",
        /// The kind is fixed by the configuration.
        Configured => "configured",
    }
}

/// What the shift management reports at one sample.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ShiftInfo {
    /// Kind of the shift under way.
    pub kind: ShiftKind,
    /// The gear decision of this sample.
    pub decision: Decision,
    /// Why the present shift has its kind.
    pub kind_reason: KindReason,
    /// Estimated resistance as an equivalent grade \[%\]: the resistance torque the controller
    /// infers from its motor torque and the measured acceleration, over `m g r`. Rolling
    /// resistance is included, so a flat road reads a few percent. 0 when not estimated.
    pub resistance_grade_percent: f64,
}

impl ShiftInfo {
    /// Nothing to report.
    pub const NONE: ShiftInfo = ShiftInfo {
        kind: ShiftKind::None,
        decision: Decision::None,
        kind_reason: KindReason::None,
        resistance_grade_percent: 0.0,
    };
}

named_enum! {
    /// Why the controller did what it did, when that is worth saying.
    Reason {
        /// Nothing to report.
        None => "",
        /// A shift was requested but this controller does not shift.
        ShiftNotSupported => "shift-not-supported",
        /// A measurement was not finite; the last command is held.
        MeasurementNotFinite => "measurement-not-finite",
        /// A measurement was outside its plausible range; the last command is held.
        MeasurementImplausible => "measurement-implausible",
        /// The demand was not finite; the last command is held.
        DemandNotFinite => "demand-not-finite",
        /// The downshift was refused: the motor would exceed its speed limit in the low gear.
        DownshiftWouldOverspeed => "refused-downshift-overspeed",
        /// The shift was refused: a power shift needs a positive drive-torque demand.
        ShiftNeedsPositiveDemand => "refused-nonpositive-demand",
        /// A new shift request arrived during a shift; it waits for the shift to end.
        ShiftInProgress => "shift-in-progress",
        /// The tracked drive torque is bounded by the motor's torque limit (in gear), or by its
        /// torque or power limit (in a shift).
        DemandBoundedByMotor => "demand-bounded-by-motor-limit",
        /// The motor is near its speed limit: the governor cuts the torque that would speed it up.
        MotorSpeedGoverned => "motor-speed-governor",
        /// A downshift was aborted and the high gear kept: the low gear's speed rose too close
        /// to the motor's speed limit during it.
        DownshiftAbortedOverspeed => "aborted-downshift-overspeed",
        /// The downshift was refused: the motor cannot hold the off-going clutch and
        /// synchronise at the low gear's speed.
        DownshiftNeedsMotorPower => "refused-downshift-motor-power",
        /// During a shift the demand fell below zero; a power shift carries positive torque,
        /// so zero is tracked until the shift ends.
        ShiftDemandHeldAtZero => "demand-negative-held-at-zero",
        /// The shift did not lock up in time and the watchdog ended it.
        ShiftWatchdog => "shift-watchdog",
        /// Fault: the motor speed sensor is out of range, not finite, or jumps.
        FaultMotorSensor => "fault-motor-speed-sensor",
        /// Fault: the output speed sensor is out of range, not finite, or jumps.
        FaultOutputSensor => "fault-output-speed-sensor",
        /// Fault: the speeds disagree with the clamped gear (a stuck sensor, or the clutch slips).
        FaultSpeedMismatch => "fault-speeds-disagree-in-gear",
        /// A shift was aborted: the gear is held a while before it is tried again.
        ShiftRetryWait => "shift-retry-wait",
        /// Fault: in a shift the motor speed does not follow the modelled torques (the motor
        /// speed sensor, or an actuator that does not do what it is told).
        FaultMotorResponse => "fault-motor-response",
        /// Fault: in a shift a clutch the model has open holds (stuck closed, or dragging).
        FaultClutchHolds => "fault-clutch-not-released",
        /// The shift was refused: the machine rolls back against the demand.
        ShiftRefusedRollingBack => "refused-rolling-back",
        /// The shift was aborted before its handover and the gear kept: the machine began to
        /// roll back against the demand.
        ShiftAbortedRollingBack => "aborted-rolling-back",
        /// The motor's braking at its speed limit is not enough: the service brake holds the
        /// speed (the brake module).
        BrakeSpeedGovernor => "brake-speed-governor",
        /// The machine rolled back against the demand and gained speed: the service brake stops
        /// and holds it (the brake module).
        BrakeRollBackStop => "brake-roll-back-stop",
        /// A shift was refused: the estimator has not settled since power-up (its road load is
        /// not yet known to hand torque over on).
        ShiftRefusedEstimatorSettling => "refused-estimator-settling",
        /// In gear, the drive torque is bounded by the motor's power at its speed:
        /// `|T_d| <= eta P_max / |w_v|` in steady state (above the corner speed `P_max / T_max`).
        DemandBoundedByMotorPower => "demand-bounded-by-motor-power",
        /// After a bound in a shift, the tracked torque is still below the demand on its way
        /// back: along a ramp while the slip falls fast, held while it nears zero (raising it
        /// then would speed the slip through zero and enlarge the lock-up step), along a ramp
        /// again after the lock-up.
        DemandReturningAfterBound => "demand-returning-after-bound",
    }
}

/// What the controller reports besides its commands.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Telemetry {
    /// Present phase.
    pub phase: Phase,
    /// Gear whose clutch carries the drive (the off-going gear until lock-up of the oncoming).
    pub gear: Gear,
    /// Why, if anything is worth saying.
    pub reason: Reason,
    /// The controller's own estimate of the wheel acceleration \[rad/s²\].
    pub accel_v_est_rad_s2: f64,
    /// The controller's estimate of the rate of the controlled slip \[rad/s²\] (0 in drive).
    pub slip_rate_est_rad_s2: f64,
    /// The drive torque the controller tracks after its limits \[N·m\].
    pub demand_tracked_nm: f64,
    /// Shift management ([`ShiftInfo::NONE`] for controllers without one).
    pub shift: ShiftInfo,
    /// What the controller's estimator makes of the machine at this sample (`None` for a
    /// controller without one).
    pub estimate: Option<Estimated>,
}

/// The estimator's view of the machine at one sample, as the controller reports it: what a
/// calibration engineer logs beside the measured speeds to see what the controller believed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Estimated {
    /// Motor speed `ŵ_m` \[rad/s\].
    pub omega_m_rad_s: f64,
    /// Wheel speed `ŵ_v` \[rad/s\].
    pub omega_v_rad_s: f64,
    /// Slip of each clutch, `ŵ_m - R_k ŵ_v` \[rad/s\].
    pub slip_rad_s: [f64; 2],
    /// Rate of each clutch's slip \[rad/s²\].
    pub slip_rate_rad_s2: [f64; 2],
    /// Road load at the wheels \[N·m\].
    pub load_nm: f64,
    /// Each clutch's friction gain, its capacity per commanded capacity, as the controller
    /// uses it \[-\].
    pub gain: [f64; 2],
}

impl Telemetry {
    /// Telemetry in drive in `gear`, with nothing to report.
    pub const fn drive(gear: Gear) -> Self {
        Self {
            phase: Phase::Drive,
            gear,
            reason: Reason::None,
            accel_v_est_rad_s2: 0.0,
            slip_rate_est_rad_s2: 0.0,
            demand_tracked_nm: 0.0,
            shift: ShiftInfo::NONE,
            estimate: None,
        }
    }
}
