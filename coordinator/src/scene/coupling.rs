//! `[coupling]` and `[output]`: the tables the coordinator itself reads.

use interface::FieldError;
use serde::Deserialize;

use crate::implicit::{Acceleration, ImplicitConfig};
use crate::rejection::AdaptiveConfig;

/// How the two participants take turns within a coupling step.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum CouplingScheme {
    /// The DEM steps first against the beam's motion extrapolated from its last state
    /// (position + velocity * dt); then the beam steps under the DEM's window-averaged force.
    SerialDemFirst,
    /// The beam steps first under the previous window's force; the DEM then sees the beam's new
    /// motion, interpolated linearly in time over the window.
    SerialBeamFirst,
    /// Both step from the same state at once (the DEM on extrapolated motion, the beam on the
    /// previous force); in coupled mode they compute concurrently.
    Parallel,
    /// Each step iterated, both participants rolled back between iterations, until the DEM's
    /// force and the force the beam stepped with agree ([`crate::implicit`]).
    Implicit,
}

impl CouplingScheme {
    /// The name used in scenes and summaries.
    pub fn name(self) -> &'static str {
        match self {
            CouplingScheme::SerialDemFirst => "serial-dem-first",
            CouplingScheme::SerialBeamFirst => "serial-beam-first",
            CouplingScheme::Parallel => "parallel",
            CouplingScheme::Implicit => "implicit",
        }
    }
}

/// Whether the coordinator places the processes of a coupled run on CPUs (see
/// [`crate::placement`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Placement {
    /// Pin each process to the CPUs the plan for the scheme and the machine gives it.
    #[default]
    Auto,
    /// Leave the processes to the operating system's scheduler.
    Off,
}

/// How the interface values of a coupled run travel between the participants (see
/// [`crate::scheme`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Routing {
    /// Each participant's transport receives its partner's replies and takes its inputs from
    /// them; the coordinator sends commands ahead and keeps the accounts.
    #[default]
    Direct,
    /// Every value goes through the coordinator, which sends it on in the next command.
    Coordinator,
}

impl Routing {
    /// The routing's name in scenes and summaries.
    pub fn name(self) -> &'static str {
        match self {
            Routing::Direct => "direct",
            Routing::Coordinator => "coordinator",
        }
    }
}

fn default_scheme() -> CouplingScheme {
    CouplingScheme::SerialDemFirst
}
/// Polling past the predicted end of a wait catches a step that runs long (a Verlet rebuild, an
/// output step) without a wake-up. Measured with the solver dummies on 2 vCPUs (`cargo bench -p
/// coordinator --bench exchange`): 23 us per round trip with no budget, 6.6 us at 30 us, 6.5 us at
/// 1000 us. Waiters yield between polls, so a long budget costs a partner on the same core little.
fn default_spin_us() -> f64 {
    1000.0
}

/// `[coupling]`: the common time step and how the participants meet. Every key here is the
/// coordinator's; each participant's own knobs live in its table (`[dem]`, `[beam]`).
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CouplingConfig {
    /// Coupling step (the exchange window), s.
    pub dt: f64,
    /// Coupling scheme.
    #[serde(default = "default_scheme")]
    pub scheme: CouplingScheme,
    /// How long a waiting process busy-polls before it blocks, microseconds (coupled mode).
    #[serde(default = "default_spin_us")]
    pub spin_us: f64,
    /// CPU placement of the coupled run's processes: `auto` (default) or `off`.
    #[serde(default)]
    pub placement: Placement,
    /// How a coupled run's interface values travel: `direct` (default) or `coordinator`.
    #[serde(default)]
    pub routing: Routing,
    /// Implicit scheme: how the next guess is formed (default `iqn-ils`).
    pub acceleration: Option<Acceleration>,
    /// Implicit scheme: relative residual of convergence (default 1e-3).
    pub tolerance: Option<f64>,
    /// Implicit scheme: iterations per step at most (default 50).
    pub max_iterations: Option<u32>,
    /// Implicit scheme: the relaxation factor (default 0.5).
    pub relaxation: Option<f64>,
    /// Implicit scheme: past steps whose quasi-Newton columns are reused (default 8).
    pub reuse: Option<u32>,
    /// Implicit scheme: the QR filter of near-dependent columns (default 1e-2).
    pub filter: Option<f64>,
    /// Implicit scheme: quasi-Newton columns at most (default 60).
    pub max_columns: Option<u32>,
    /// Step rejection: retry a discarded or refused step at shorter windows (default false).
    #[serde(default)]
    pub adaptive: bool,
    /// Step rejection: halvings of the step at most (default 4).
    pub max_halvings: Option<u32>,
}

impl CouplingConfig {
    /// The implicit scheme's settings with their defaults, when the scheme is implicit.
    pub fn implicit(&self) -> Option<ImplicitConfig> {
        let d = ImplicitConfig::default();
        (self.scheme == CouplingScheme::Implicit).then(|| ImplicitConfig {
            acceleration: self.acceleration.unwrap_or(d.acceleration),
            tolerance: self.tolerance.unwrap_or(d.tolerance),
            max_iterations: self.max_iterations.unwrap_or(d.max_iterations),
            relaxation: self.relaxation.unwrap_or(d.relaxation),
            reuse: self.reuse.unwrap_or(d.reuse),
            filter: self.filter.unwrap_or(d.filter),
            max_columns: self.max_columns.unwrap_or(d.max_columns),
        })
    }

    /// Step rejection's settings, when `adaptive = true`.
    pub fn adaptive(&self) -> Option<AdaptiveConfig> {
        self.adaptive.then(|| AdaptiveConfig {
            max_halvings: self
                .max_halvings
                .unwrap_or(AdaptiveConfig::default().max_halvings),
        })
    }

    /// Refuse a step-rejection limit without step rejection, or out of range, naming the key.
    pub fn validate_adaptive(&self) -> Result<(), FieldError> {
        match (self.adaptive, self.max_halvings) {
            (false, Some(_)) => Err(FieldError::new(
                "coupling.max_halvings",
                "is read only with coupling.adaptive = true",
            )),
            (true, Some(n)) if !(1..=20).contains(&n) => Err(FieldError::new(
                "coupling.max_halvings",
                format!("must be 1 to 20 (a step of dt / 2^20 at the finest), got {n}"),
            )),
            _ => Ok(()),
        }
    }

    /// Refuse implicit settings out of range, or given to another scheme (where they would do
    /// nothing), naming the key.
    pub fn validate_implicit(&self) -> Result<(), FieldError> {
        let given = [
            ("acceleration", self.acceleration.is_some()),
            ("tolerance", self.tolerance.is_some()),
            ("max_iterations", self.max_iterations.is_some()),
            ("relaxation", self.relaxation.is_some()),
            ("reuse", self.reuse.is_some()),
            ("filter", self.filter.is_some()),
            ("max_columns", self.max_columns.is_some()),
        ];
        let Some(c) = self.implicit() else {
            return match given.iter().find(|(_, set)| *set) {
                Some((key, _)) => Err(FieldError::new(
                    format!("coupling.{key}"),
                    format!(
                        "is read only by coupling.scheme = \"implicit\" (the scheme is \"{}\")",
                        self.scheme.name()
                    ),
                )),
                None => Ok(()),
            };
        };
        let open = |key: &str, v: f64, lo: f64, hi: f64| {
            if v.is_finite() && v > lo && v < hi {
                Ok(())
            } else {
                Err(FieldError::new(
                    format!("coupling.{key}"),
                    format!("must lie strictly between {lo} and {hi}, got {v}"),
                ))
            }
        };
        open("tolerance", c.tolerance, 0.0, 1.0)?;
        open("relaxation", c.relaxation, 0.0, 2.0)?;
        open("filter", c.filter, 0.0, 1.0)?;
        if !(1..=10_000).contains(&c.max_iterations) {
            return Err(FieldError::new(
                "coupling.max_iterations",
                format!("must be 1 to 10000, got {}", c.max_iterations),
            ));
        }
        if c.reuse > 100 {
            return Err(FieldError::new(
                "coupling.reuse",
                format!("must be 0 to 100 past steps, got {}", c.reuse),
            ));
        }
        if !(1..=1000).contains(&c.max_columns) {
            return Err(FieldError::new(
                "coupling.max_columns",
                format!("must be 1 to 1000, got {}", c.max_columns),
            ));
        }
        Ok(())
    }
}

/// `[output]`: what lands in the output folder and how often.
#[derive(Debug, Clone, Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub struct OutputConfig {
    /// Interval between rows of `timeseries.csv`, s (0: every coupling step).
    #[serde(default)]
    pub interval: f64,
    /// Interval between ParaView frames, s (0: none; one frame at the start and end otherwise).
    #[serde(default)]
    pub frame_interval: f64,
    /// Interval between checkpoints, s (0: none).
    #[serde(default)]
    pub checkpoint_interval: f64,
}
