//! `[report]`: the claims a study's `report.md` checks, one section for every robot.
//!
//! Two claim sets, each usable with any robot, alone or together:
//!
//! - **the paper's three claims** (`docs/paper-study.md`): PID against adaptive PBC, without
//!   and with the disturbance — keys `pid_nominal`, `apbc_nominal`, `pid_disturbed`,
//!   `apbc_disturbed`, `early_window`, `late_window`, `settle_tolerance`,
//!   `counteraction_min`;
//! - **the parameter-change claim**: whether adaptation keeps every coordinate's error small
//!   after the plant changes (a payload, a parameter perturbation) — keys `apbc_nominal`,
//!   `apbc_payload`, `before_window`, `after_window`, `small_error`.
//!
//! A set is chosen by giving any key only it has; then every key of it is required.
//! `settle_tolerance` (with `settle_dwell`) also sets the settling band of the report's
//! settling times.

use serde::{Deserialize, Serialize};

use crate::ScenarioError;

/// `[report]`: which runs and windows the report's claims compare. Optional; without it
/// the report only tables. See the module docs for the two claim sets.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ReportSection {
    /// PID without disturbance (the paper's claims).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub pid_nominal: Option<String>,
    /// Adaptive passivity-based without disturbance (or parameter change); both claim sets.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub apbc_nominal: Option<String>,
    /// PID with disturbance (the paper's claims).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub pid_disturbed: Option<String>,
    /// Adaptive passivity-based with disturbance (the paper's claims).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub apbc_disturbed: Option<String>,
    /// Window of the steady state (claims 2 and 3), e.g. `"15-30"`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub late_window: Option<String>,
    /// Window before the disturbance (claim 2's baseline), e.g. `"5-10"`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub early_window: Option<String>,
    /// Claim 3 holds when the counteraction gain `k` (see the report) exceeds this on
    /// every input: that fraction of the disturbance is cancelled by the torques.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub counteraction_min: Option<f64>,
    /// The adaptive run with the parameter change (a payload or a perturbation).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub apbc_payload: Option<String>,
    /// A window before the parameter change.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub before_window: Option<String>,
    /// A window after the parameter change.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub after_window: Option<String>,
    /// The error that counts as small (the coordinates' units): the largest RMS over the
    /// coordinates in `after_window` must stay below it.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub small_error: Option<f64>,
    /// The settling band: `|e|` below this (the coordinates' units). Required by the
    /// paper's claims; elsewhere optional (none: no settling times).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub settle_tolerance: Option<f64>,
    /// An error counts as settled at `t_s` when it stays in the band from `t_s` to the end
    /// of the run and the run goes on for at least this long after `t_s` (s), so that the
    /// horizon cannot fake settling. Default 5 s.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub settle_dwell: Option<f64>,
}

/// The paper's three claims, resolved.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PaperClaims<'a> {
    /// PID without disturbance.
    pub pid_nominal: &'a str,
    /// Adaptive PBC without disturbance.
    pub apbc_nominal: &'a str,
    /// PID with disturbance.
    pub pid_disturbed: &'a str,
    /// Adaptive PBC with disturbance.
    pub apbc_disturbed: &'a str,
    /// The window before the disturbance.
    pub early_window: &'a str,
    /// The steady-state window.
    pub late_window: &'a str,
    /// The settling band.
    pub settle_tolerance: f64,
    /// The settling dwell (s).
    pub settle_dwell: f64,
    /// Claim 3's threshold on the counteraction gain.
    pub counteraction_min: f64,
}

/// The parameter-change claim, resolved.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PayloadClaim<'a> {
    /// The adaptive run without the change.
    pub apbc_nominal: &'a str,
    /// The adaptive run with the change.
    pub apbc_payload: &'a str,
    /// A window before the change.
    pub before_window: &'a str,
    /// A window after the change.
    pub after_window: &'a str,
    /// The largest RMS error that counts as small.
    pub small_error: f64,
}

/// The settling dwell without `settle_dwell` (s).
pub(crate) fn default_settle_dwell() -> f64 {
    5.0
}

const PAPER_KEYS: &str =
    "pid_nominal, apbc_nominal, pid_disturbed, apbc_disturbed, early_window, late_window, settle_tolerance, counteraction_min";
const PAYLOAD_KEYS: &str = "apbc_nominal, apbc_payload, before_window, after_window, small_error";

impl ReportSection {
    /// The keys of the paper's claims, in [`PAPER_KEYS`]'s order, each with whether it is given.
    fn paper_keys(&self) -> [(&'static str, bool); 8] {
        [
            ("pid_nominal", self.pid_nominal.is_some()),
            ("apbc_nominal", self.apbc_nominal.is_some()),
            ("pid_disturbed", self.pid_disturbed.is_some()),
            ("apbc_disturbed", self.apbc_disturbed.is_some()),
            ("early_window", self.early_window.is_some()),
            ("late_window", self.late_window.is_some()),
            ("settle_tolerance", self.settle_tolerance.is_some()),
            ("counteraction_min", self.counteraction_min.is_some()),
        ]
    }

    /// The keys of the parameter-change claim, in [`PAYLOAD_KEYS`]'s order, each with
    /// whether it is given.
    fn payload_keys(&self) -> [(&'static str, bool); 5] {
        [
            ("apbc_nominal", self.apbc_nominal.is_some()),
            ("apbc_payload", self.apbc_payload.is_some()),
            ("before_window", self.before_window.is_some()),
            ("after_window", self.after_window.is_some()),
            ("small_error", self.small_error.is_some()),
        ]
    }

    /// The paper's three claims, when every key of theirs is given.
    pub fn paper_claims(&self) -> Option<PaperClaims<'_>> {
        Some(PaperClaims {
            pid_nominal: self.pid_nominal.as_deref()?,
            apbc_nominal: self.apbc_nominal.as_deref()?,
            pid_disturbed: self.pid_disturbed.as_deref()?,
            apbc_disturbed: self.apbc_disturbed.as_deref()?,
            early_window: self.early_window.as_deref()?,
            late_window: self.late_window.as_deref()?,
            settle_tolerance: self.settle_tolerance?,
            settle_dwell: self.dwell(),
            counteraction_min: self.counteraction_min?,
        })
    }

    /// The parameter-change claim, when every key of it is given.
    pub fn payload_claim(&self) -> Option<PayloadClaim<'_>> {
        Some(PayloadClaim {
            apbc_nominal: self.apbc_nominal.as_deref()?,
            apbc_payload: self.apbc_payload.as_deref()?,
            before_window: self.before_window.as_deref()?,
            after_window: self.after_window.as_deref()?,
            small_error: self.small_error?,
        })
    }

    /// The settling dwell (s): `settle_dwell`, or 5 s.
    pub fn dwell(&self) -> f64 {
        self.settle_dwell.unwrap_or_else(default_settle_dwell)
    }

    /// The settling band and dwell (s), when `settle_tolerance` is given.
    pub fn settling(&self) -> Option<(f64, f64)> {
        Some((self.settle_tolerance?, self.dwell()))
    }

    /// Checks the section against the scenario's runs and metric windows: every claim set
    /// asked for is complete, every name is a run or a window, every number finite and
    /// > 0. `bad(key, value, allowed)` makes the error.
    pub(crate) fn validate(
        &self,
        runs: &[String],
        windows: &[String],
        bad: &dyn Fn(&str, String, &str) -> ScenarioError,
    ) -> Result<(), ScenarioError> {
        let unknown = |key: &str, name: &str, what: &str, names: &[String]| {
            bad(
                key,
                format!("{name:?}"),
                &format!("the name of {what}: one of {}", names.join(", ")),
            )
        };
        // A set is asked for by a key only it has (`apbc_nominal` and `settle_tolerance`
        // are also keys of the other set, or of the settling band).
        let asks = |keys: &[(&str, bool)]| {
            keys.iter()
                .any(|(k, given)| *given && !["apbc_nominal", "settle_tolerance"].contains(k))
        };
        let (paper_keys, payload_keys) = (self.paper_keys(), self.payload_keys());
        let (paper, payload) = (asks(&paper_keys), asks(&payload_keys));
        if !paper && !payload {
            return Err(bad(
                "report",
                "a table with neither claim set".into(),
                &format!("the paper's claims ({PAPER_KEYS}) or the parameter-change claim ({PAYLOAD_KEYS}), or both"),
            ));
        }
        let missing = |key: &str, set: &str, keys: &str| {
            bad(
                &format!("report.{key}"),
                "missing".into(),
                &format!("a value: {set} {keys}"),
            )
        };
        for (asked, keys, set, all) in [
            (paper, &paper_keys[..], "the paper's claims need", PAPER_KEYS),
            (
                payload,
                &payload_keys[..],
                "the parameter-change claim needs",
                PAYLOAD_KEYS,
            ),
        ] {
            if let Some((key, _)) = keys.iter().find(|(_, given)| asked && !given) {
                return Err(missing(key, set, all));
            }
        }
        for (key, name) in [
            ("pid_nominal", &self.pid_nominal),
            ("apbc_nominal", &self.apbc_nominal),
            ("pid_disturbed", &self.pid_disturbed),
            ("apbc_disturbed", &self.apbc_disturbed),
            ("apbc_payload", &self.apbc_payload),
        ] {
            if let Some(name) = name.as_ref().filter(|n| !runs.contains(n)) {
                return Err(unknown(&format!("report.{key}"), name, "a run of this scenario", runs));
            }
        }
        for (key, name) in [
            ("late_window", &self.late_window),
            ("early_window", &self.early_window),
            ("before_window", &self.before_window),
            ("after_window", &self.after_window),
        ] {
            if let Some(name) = name.as_ref().filter(|n| !windows.contains(n)) {
                return Err(unknown(
                    &format!("report.{key}"),
                    name,
                    "a window of [metrics]",
                    windows,
                ));
            }
        }
        // A dwell as long as the horizon is allowed (a shortened study keeps its
        // [report]); the report then says that nothing can settle.
        for (key, value, allowed) in [
            ("counteraction_min", self.counteraction_min, "a finite number > 0"),
            ("small_error", self.small_error, "a finite number > 0"),
            ("settle_tolerance", self.settle_tolerance, "a finite number > 0"),
            ("settle_dwell", self.settle_dwell, "a finite number > 0 (s)"),
        ] {
            if let Some(v) = value.filter(|v| !(v.is_finite() && *v > 0.0)) {
                return Err(bad(&format!("report.{key}"), crate::study::scenario::num(v), allowed));
            }
        }
        Ok(())
    }
}
