//! The input guard every controller shares: a sample it cannot act on (a measurement or a
//! demand that is not a finite number) holds the last command, and the telemetry says why.
//!
//! The paper's controller has a sensor monitor ([`crate::monitor`]) that turns implausible
//! readings into a fault and its reaction; it guards the demand only. The others guard both.

use crate::{Command, Phase, Reason, Telemetry};

/// The last command held, the telemetry in [`Phase::Safe`] with `reason`.
#[inline]
pub fn hold(last: Command, mut tel: Telemetry, reason: Reason) -> (Command, Telemetry) {
    tel.phase = Phase::Safe;
    tel.reason = reason;
    (last, tel)
}
