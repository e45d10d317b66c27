//! `[coupling]` and `[output]`: the tables the coordinator itself reads.

use serde::Deserialize;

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
}

impl CouplingScheme {
    /// The name used in scenes and summaries.
    pub fn name(self) -> &'static str {
        match self {
            CouplingScheme::SerialDemFirst => "serial-dem-first",
            CouplingScheme::SerialBeamFirst => "serial-beam-first",
            CouplingScheme::Parallel => "parallel",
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
