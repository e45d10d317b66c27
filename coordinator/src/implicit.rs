//! Implicit coupling: each coupling step is iterated until the granular side's force and the
//! force the beam stepped with agree.
//!
//! A staggered scheme hands the beam a force computed against a guess of its motion; with a heavy
//! layer on a light beam that error is amplified by the mass ratio every step (the added-mass
//! instability, docs/stability.md). Here the step is a fixed point: the beam steps under a guessed
//! force `F~`, the DEM steps against the motion that produced (the window from the beam's position
//! at the step's start to its new one), and returns `F = H(F~)`; both are rolled back to the
//! step's start ([`interface::wire::Kind::Rollback`]) and the beam steps again under a better
//! guess, until the residual `r = F - F~` is small. The guess is improved as preCICE does
//! (Uekermann's thesis; Degroote, Bathe & Vierendeels 2009 for IQN-ILS):
//! - `constant`: `F~ += omega r`;
//! - `aitken`: the same with `omega` from Aitken's delta-squared rule, reset each step to at most
//!   `relaxation`;
//! - `iqn-ils`: an interface quasi-Newton step from the least-squares inverse Jacobian of the
//!   residual built from the differences of past iterates, of this step and of the last `reuse`
//!   steps, near-dependent columns filtered out of the QR decomposition, and never more columns
//!   than the interface has values (more could only be dependent).
//!
//! The iteration is the coordinator's arithmetic on the values it receives, the same code for
//! both transports, so coupled and monolithic runs stay bit-identical.

use serde::{Deserialize, Serialize};

/// How the next guess of the interface force is formed from the last residual.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Acceleration {
    /// Constant under-relaxation by `coupling.relaxation`.
    Constant,
    /// Aitken's dynamic under-relaxation.
    Aitken,
    /// Interface quasi-Newton, inverse least squares (IQN-ILS).
    IqnIls,
}

impl Acceleration {
    /// The name in scenes and summaries.
    pub fn name(self) -> &'static str {
        match self {
            Acceleration::Constant => "constant",
            Acceleration::Aitken => "aitken",
            Acceleration::IqnIls => "iqn-ils",
        }
    }
}

/// The implicit scheme's settings (`[coupling]` keys, read only with `scheme = "implicit"`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ImplicitConfig {
    /// `coupling.acceleration`.
    pub acceleration: Acceleration,
    /// `coupling.tolerance` (default 1e-3): converged when `|r| <= tolerance * max(|F|, |F~|, |F|max / 1000)`
    /// (2-norms over every sample's force; `|F|max` the largest accepted window force of the
    /// run, so a grazing contact of a loaded interface does not iterate to the limit).
    pub tolerance: f64,
    /// `coupling.max_iterations`: iterations per step at most; a step still above ten times the
    /// tolerance then stops the run (exit status 3); one within it is accepted and counted.
    pub max_iterations: u32,
    /// `coupling.relaxation`: `omega` of constant relaxation, the first (largest) one of Aitken's
    /// and of the first IQN-ILS iteration without columns.
    pub relaxation: f64,
    /// `coupling.reuse`: past steps whose IQN-ILS columns are reused.
    pub reuse: u32,
    /// `coupling.filter`: a column whose component orthogonal to the newer ones is below this
    /// fraction of its norm is left out of the least-squares problem (QR2 filter).
    pub filter: f64,
    /// `coupling.max_columns`: IQN-ILS columns at most (and no more than the interface has values).
    pub max_columns: u32,
}

impl Default for ImplicitConfig {
    fn default() -> Self {
        ImplicitConfig {
            acceleration: Acceleration::IqnIls,
            tolerance: 1e-3,
            max_iterations: 50,
            relaxation: 0.5,
            reuse: 8,
            filter: 1e-2,
            max_columns: 60,
        }
    }
}

/// What iterating one coupling step took.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct StepIterations {
    /// Iterations (beam and DEM steps) of the step, at least 1.
    pub iterations: u32,
    /// The last residual over its scale (see [`ImplicitConfig::tolerance`]).
    pub residual: f64,
    /// Whether it fell below the tolerance.
    pub converged: bool,
    /// The interface map's largest gain, estimated from a relaxed guess that diverged (see
    /// [`Iteration::gain`]); `None` when no guess diverged.
    pub gain: Option<f64>,
    /// Iterations constant relaxation would still need at that gain, when more than were left
    /// (the step stops iterating there when step rejection can retry it at shorter windows).
    pub hopeless: Option<f64>,
}

/// Iterations without a smaller residual after which a step within ten times the tolerance is
/// accepted: the granular side's force is not smooth below some level (contacts opening and
/// closing, friction sticking and slipping within the window), and iterating at that level only
/// costs.
pub const STAGNATION: u32 = 8;

/// The accelerator's memory that crosses steps (kept in checkpoints so a restart continues with
/// the same bits).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct Memory {
    /// IQN-ILS columns of past steps, newest step first: `(V, W)` pairs of residual and output
    /// differences.
    past: Vec<Vec<(Vec<f64>, Vec<f64>)>>,
    /// Aitken's last factor.
    omega: Option<f64>,
    /// The largest accepted window force (2-norm) so far, N.
    peak_force: f64,
}

/// One step's iteration state.
#[derive(Debug)]
pub struct Iteration<'a> {
    config: ImplicitConfig,
    memory: &'a mut Memory,
    /// This step's columns, newest first.
    columns: Vec<(Vec<f64>, Vec<f64>)>,
    last: Option<(Vec<f64>, Vec<f64>)>,
    /// The guess of this step with the smallest residual so far, its answer and residual norm.
    best: Option<(Vec<f64>, Vec<f64>, f64)>,
    /// Restarts of this step (columns dropped after a divergent guess).
    restarts: u32,
    /// The largest gain seen (see [`Iteration::gain`]).
    gain: Option<f64>,
    /// Residual norms since the last restart, oldest first.
    since_restart: Vec<f64>,
    omega: f64,
    k: u32,
}

impl<'a> Iteration<'a> {
    /// Start iterating a step with `memory` of the earlier ones.
    pub fn new(config: ImplicitConfig, memory: &'a mut Memory) -> Self {
        let omega = match (config.acceleration, memory.omega) {
            (Acceleration::Aitken, Some(w)) => w.abs().min(config.relaxation) * w.signum(),
            _ => config.relaxation,
        };
        Iteration {
            config,
            memory,
            columns: Vec::new(),
            last: None,
            best: None,
            restarts: 0,
            gain: None,
            since_restart: Vec::new(),
            omega,
            k: 0,
        }
    }

    /// The residual's size over its scale for the guess `input` and the DEM's answer `output`.
    pub fn residual(&self, input: &[f64], output: &[f64]) -> f64 {
        let r = norm_diff(output, input);
        let scale = norm(output)
            .max(norm(input))
            .max(1e-3 * self.memory.peak_force);
        if r == 0.0 {
            0.0
        } else if scale > 0.0 {
            r / scale
        } else {
            f64::INFINITY
        }
    }

    /// Take iteration `k`'s answer `output` to the guess `input`; the next guess is written into
    /// `input`.
    ///
    /// A guess whose residual is ten times the smallest of the step came from columns that no
    /// longer describe the interface (a contact set that changed, reused steps of another
    /// state): the quasi-Newton columns are dropped, of this step and the reused ones, and the
    /// iteration restarts by relaxation from the best guess so far.
    pub fn next_guess(&mut self, input: &mut [f64], output: &[f64]) {
        let r: Vec<f64> = output
            .iter()
            .zip(input.iter())
            .map(|(f, g)| f - g)
            .collect();
        let size = norm(&r);
        if let (Some((r_old, _)), Acceleration::Constant) = (&self.last, self.config.acceleration) {
            // Relaxation by omega multiplies the residual's component along an eigenvalue
            // lambda of the map by 1 - omega (1 - lambda). A growth by q > 1 with the sign
            // flipped (the interface's case: the layer pushes back, lambda < 0) says
            // |lambda| >= (1 + q) / omega - 1 in the direction that grew; without the flip,
            // lambda >= 1 + (q - 1) / omega.
            let q = size / norm(r_old).max(f64::MIN_POSITIVE);
            if q > 1.0 {
                let lambda = if dot(&r, r_old) < 0.0 {
                    (1.0 + q) / self.omega - 1.0
                } else {
                    1.0 + (q - 1.0) / self.omega
                };
                self.gain = Some(self.gain.map_or(lambda, |g| g.max(lambda)));
            }
        }
        match &self.best {
            Some((_, _, best)) if size > 10.0 * best => {
                let (best_input, best_output, _) = self.best.clone().expect("matched");
                self.columns.clear();
                self.memory.past.clear();
                self.last = None;
                self.restarts += 1;
                self.since_restart.clear();
                let r_best: Vec<f64> = best_output
                    .iter()
                    .zip(&best_input)
                    .map(|(f, g)| f - g)
                    .collect();
                input.copy_from_slice(&best_input);
                // Each restart relaxes harder, for the rest of the step: the map amplifies more
                // than the last factor allowed.
                self.omega = self.config.relaxation / f64::from(1 + self.restarts);
                relax(input, &r_best, self.omega);
                self.k += 1;
                return;
            }
            Some((_, _, best)) if size >= *best => {}
            _ => self.best = Some((input.to_vec(), output.to_vec(), size)),
        }
        self.since_restart.push(size);
        let previous = self.last.replace((r.clone(), output.to_vec()));
        self.k += 1;
        match self.config.acceleration {
            Acceleration::Constant => relax(input, &r, self.omega),
            Acceleration::Aitken => {
                if let Some((r_old, _)) = &previous {
                    let dr: Vec<f64> = r.iter().zip(r_old).map(|(a, b)| a - b).collect();
                    let denominator = dot(&dr, &dr);
                    if denominator > 0.0 {
                        self.omega = -self.omega * dot(r_old, &dr) / denominator;
                    }
                }
                relax(input, &r, self.omega);
            }
            Acceleration::IqnIls => {
                if let Some((r_old, out_old)) = previous {
                    let dv: Vec<f64> = r.iter().zip(&r_old).map(|(a, b)| a - b).collect();
                    let dw: Vec<f64> = output.iter().zip(&out_old).map(|(a, b)| a - b).collect();
                    self.columns.insert(0, (dv, dw));
                }
                if !self.quasi_newton(input, &r, output) {
                    relax(input, &r, self.omega);
                }
            }
        }
    }

    /// The interface map's largest gain seen in this step: a relaxed guess whose residual grew
    /// bounds it from below (constant relaxation only; the accelerated schemes change the factor
    /// every iteration).
    pub fn gain(&self) -> Option<f64> {
        self.gain
    }

    /// Iterations constant relaxation still needs, when that is more than the `left` ones, to
    /// bring `residual` to the tolerance; `None` when it may still make it. Two measures, both
    /// from what this step's iterations showed:
    /// - diverging: a factor converges only below `2 / (1 + G)` at gain `G`, and each restart
    ///   lowers it to `relaxation / (1 + restarts)`, so it needs about
    ///   `relaxation (1 + G) / 2 - 1` restarts in all;
    /// - converging: at the contraction per iteration of the last three since the last
    ///   restart, `ln(residual / tolerance) / -ln(rate)` iterations.
    pub fn hopeless(&self, residual: f64, left: u32) -> Option<f64> {
        if self.config.acceleration != Acceleration::Constant {
            return None;
        }
        let left = f64::from(left);
        if let Some(gain) = self.gain {
            let restarts = self.config.relaxation * (1.0 + gain) / 2.0 - 1.0;
            let needed = restarts - f64::from(self.restarts);
            if needed > left {
                return Some(needed);
            }
        }
        if let [.., first, _, _, last] = self.since_restart[..] {
            let rate = (last / first).powf(1.0 / 3.0);
            if rate < 1.0 {
                let needed = (residual / self.config.tolerance).ln() / -rate.ln();
                if needed > left {
                    return Some(needed);
                }
            }
        }
        None
    }

    /// `F~ = F + W alpha` with `alpha` minimizing `|V alpha + r|`, over this step's columns and
    /// the reused ones (newest first, at most `max_columns` and no more than the values). False
    /// when no column survives the filter.
    fn quasi_newton(&self, input: &mut [f64], r: &[f64], output: &[f64]) -> bool {
        let limit = (self.config.max_columns as usize).min(r.len());
        let all: Vec<&(Vec<f64>, Vec<f64>)> = self
            .columns
            .iter()
            .chain(self.memory.past.iter().flatten())
            .take(limit)
            .collect();
        // Modified Gram-Schmidt on the V columns, newest first, dropping near-dependent ones.
        let mut q: Vec<Vec<f64>> = Vec::new();
        let mut rr: Vec<Vec<f64>> = Vec::new(); // row j of R, over the kept columns
        let mut kept: Vec<usize> = Vec::new();
        for (i, (v, _)) in all.iter().enumerate() {
            let original = norm(v);
            if original == 0.0 {
                continue;
            }
            let mut u = v.clone();
            let mut coefficients = Vec::with_capacity(q.len());
            for qj in &q {
                let c = dot(qj, &u);
                for (a, b) in u.iter_mut().zip(qj) {
                    *a -= c * b;
                }
                coefficients.push(c);
            }
            let length = norm(&u);
            if length < self.config.filter * original {
                continue;
            }
            for (row, c) in rr.iter_mut().zip(&coefficients) {
                row.push(*c);
            }
            let mut row = vec![0.0; kept.len()];
            row.push(length);
            rr.push(row);
            u.iter_mut().for_each(|a| *a /= length);
            q.push(u);
            kept.push(i);
        }
        if kept.is_empty() {
            return false;
        }
        // R alpha = -Q^T r, by back substitution (R is upper triangular: rr[j][i], i >= j).
        let m = kept.len();
        let rhs: Vec<f64> = q.iter().map(|qj| -dot(qj, r)).collect();
        let mut alpha = vec![0.0; m];
        for j in (0..m).rev() {
            let mut s = rhs[j];
            for i in j + 1..m {
                s -= rr[j][i] * alpha[i];
            }
            alpha[j] = s / rr[j][j];
        }
        input.copy_from_slice(output);
        for (a, &i) in alpha.iter().zip(&kept) {
            let w = &all[i].1;
            for (x, wi) in input.iter_mut().zip(w) {
                *x += a * wi;
            }
        }
        true
    }

    /// End the step with the accepted window force `output`: keep this step's columns for the
    /// next ones and what the next step starts from.
    pub fn finish(self, output: &[f64]) {
        let memory = self.memory;
        memory.peak_force = memory.peak_force.max(norm(output));
        if self.config.acceleration == Acceleration::Aitken {
            memory.omega = Some(self.omega);
        }
        if self.config.acceleration == Acceleration::IqnIls && self.config.reuse > 0 {
            if !self.columns.is_empty() {
                memory.past.insert(0, self.columns);
            }
            memory.past.truncate(self.config.reuse as usize);
        }
    }
}

/// The iterations of a run, for its summary.
#[derive(Debug, Clone)]
pub struct IterationTally {
    config: ImplicitConfig,
    steps: u64,
    total: u64,
    most: u32,
    loose: u64,
    worst_residual: f64,
}

impl IterationTally {
    /// An empty tally for a run with `config`.
    pub fn new(config: ImplicitConfig) -> Self {
        IterationTally {
            config,
            steps: 0,
            total: 0,
            most: 0,
            loose: 0,
            worst_residual: 0.0,
        }
    }

    /// Count one step.
    pub fn add(&mut self, it: StepIterations) {
        self.steps += 1;
        self.total += u64::from(it.iterations);
        self.most = self.most.max(it.iterations);
        self.loose += u64::from(!it.converged);
        self.worst_residual = self.worst_residual.max(it.residual);
    }

    /// `implicit` for `summary.json`.
    pub fn summary(&self) -> serde_json::Value {
        let c = &self.config;
        serde_json::json!({
            "acceleration": c.acceleration.name(),
            "tolerance": c.tolerance,
            "max_iterations": c.max_iterations,
            "relaxation": c.relaxation,
            "reuse": c.reuse,
            "filter": c.filter,
            "max_columns": c.max_columns,
            "steps": self.steps,
            "iterations": self.total,
            "iterations_per_step": if self.steps > 0 {
                self.total as f64 / self.steps as f64
            } else {
                0.0
            },
            "most_iterations": self.most,
            "steps_not_converged": self.loose,
            "worst_residual": self.worst_residual,
        })
    }

    /// A warning for a run that accepted steps above the tolerance (within ten times it).
    pub fn warning(&self) -> Option<String> {
        (self.loose > 0).then(|| {
            format!(
                "{} of {} implicit steps reached coupling.max_iterations = {} above \
                 coupling.tolerance = {:e} (worst residual {:.2e}, accepted within ten times \
                 the tolerance)",
                self.loose,
                self.steps,
                self.config.max_iterations,
                self.config.tolerance,
                self.worst_residual
            )
        })
    }
}

fn relax(input: &mut [f64], r: &[f64], omega: f64) {
    for (x, ri) in input.iter_mut().zip(r) {
        *x += omega * ri;
    }
}

fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

fn norm(a: &[f64]) -> f64 {
    dot(a, a).sqrt()
}

fn norm_diff(a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y) * (x - y))
        .sum::<f64>()
        .sqrt()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A linear fixed point `H(x) = A x + b` whose plain iteration diverges (spectral radius
    /// above 1, as the added-mass operator of a heavy layer): every acceleration must find
    /// `x = (I - A)^{-1} b`, and IQN-ILS in at most `n + 1` iterations (it is exact for a
    /// linear map once its columns span the space).
    fn solve(acceleration: Acceleration, relaxation: f64) -> (u32, Vec<f64>) {
        let a = [[-3.0, 0.5, 0.0], [0.2, -2.0, 0.1], [0.0, 0.4, -1.5]];
        let b = [1.0, -2.0, 0.5];
        let h = |x: &[f64]| -> Vec<f64> {
            (0..3)
                .map(|i| (0..3).map(|j| a[i][j] * x[j]).sum::<f64>() + b[i])
                .collect()
        };
        let config = ImplicitConfig {
            acceleration,
            relaxation,
            tolerance: 1e-12,
            max_iterations: 400,
            ..ImplicitConfig::default()
        };
        let mut memory = Memory::default();
        let mut it = Iteration::new(config, &mut memory);
        let mut x = vec![0.0; 3];
        for k in 1..=config.max_iterations {
            let y = h(&x);
            if it.residual(&x, &y) <= config.tolerance {
                it.finish(&y);
                return (k, y);
            }
            it.next_guess(&mut x, &y);
        }
        panic!("{acceleration:?} did not converge");
    }

    fn exact() -> Vec<f64> {
        // (I - A) x = b solved by hand-checked Cramer's rule: the test's reference.
        let m = [[4.0, -0.5, 0.0], [-0.2, 3.0, -0.1], [0.0, -0.4, 2.5]];
        let b = [1.0, -2.0, 0.5];
        let det = |m: [[f64; 3]; 3]| {
            m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1])
                - m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0])
                + m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0])
        };
        let d = det(m);
        (0..3)
            .map(|c| {
                let mut mc = m;
                for r in 0..3 {
                    mc[r][c] = b[r];
                }
                det(mc) / d
            })
            .collect()
    }

    #[test]
    fn every_acceleration_converges_on_a_divergent_linear_map() {
        let x = exact();
        let (kc, yc) = solve(Acceleration::Constant, 0.2);
        let (ka, ya) = solve(Acceleration::Aitken, 0.2);
        let (kq, yq) = solve(Acceleration::IqnIls, 0.2);
        for y in [&yc, &ya, &yq] {
            for (a, b) in y.iter().zip(&x) {
                assert!((a - b).abs() < 1e-10, "{y:?} against {x:?}");
            }
        }
        assert!(
            kq <= 5,
            "IQN-ILS is exact on a 3-value linear map after 3 columns: {kq}"
        );
        assert!(
            ka < kc && kq < ka,
            "constant {kc}, aitken {ka}, iqn-ils {kq}"
        );
    }

    #[test]
    fn constant_relaxation_on_a_map_of_large_gain_gives_up_at_once_with_the_gain() {
        // H(x) = -1000 x + 1, the stiff contact's interface map: relaxed by 0.5 the residual is
        // multiplied by 1 - 0.5 * 1001 = -499.5, which says the gain is (1 + 499.5) / 0.5 - 1
        // = 1000. A factor converges only below 2 / 1001, which the restarts (0.5 / (1 + k))
        // reach after about 249 of them; the divergent guess was the first, so 248.25 are
        // left, far more than the 48 iterations allowed: it gives up at once.
        let config = ImplicitConfig {
            acceleration: Acceleration::Constant,
            relaxation: 0.5,
            tolerance: 1e-10,
            max_iterations: 50,
            ..ImplicitConfig::default()
        };
        let mut memory = Memory::default();
        let mut it = Iteration::new(config, &mut memory);
        let mut x = [0.0];
        let mut given_up = None;
        for k in 1..=config.max_iterations {
            let y = [-1000.0 * x[0] + 1.0];
            let residual = it.residual(&x, &y);
            it.next_guess(&mut x, &y);
            if let Some(needed) = it.hopeless(residual, config.max_iterations - k) {
                given_up = Some((k, needed));
                break;
            }
        }
        let (k, needed) = given_up.expect("gave up");
        let gain = it.gain().expect("gain");
        assert!((gain - 1000.0).abs() < 1e-6, "gain {gain}");
        assert_eq!(k, 2, "after the first divergent guess");
        assert!((needed - 248.25).abs() < 1e-6, "needed {needed}");
        // The accelerated schemes never give up this way (their factor changes every
        // iteration, so a growth does not measure the gain).
        let iqn = ImplicitConfig {
            acceleration: Acceleration::IqnIls,
            ..config
        };
        let mut memory = Memory::default();
        let mut it = Iteration::new(iqn, &mut memory);
        let mut x = [0.0];
        for _ in 0..4 {
            let y = [-1000.0 * x[0] + 1.0];
            it.next_guess(&mut x, &y);
            assert!(it.hopeless(1.0, 0).is_none() && it.gain().is_none());
        }
    }

    #[test]
    fn a_relaxation_too_large_for_the_map_is_restarted_smaller_until_it_converges() {
        // omega (1 - lambda) must lie in (0, 2) for every eigenvalue; at 0.9 and lambda = -3 it
        // is 3.6 and plain relaxation diverges. The restart from the best guess halves omega to
        // 0.45 (1.8: converging), so the step converges after one restart.
        let config = ImplicitConfig {
            acceleration: Acceleration::Constant,
            relaxation: 0.9,
            tolerance: 1e-10,
            ..ImplicitConfig::default()
        };
        let mut memory = Memory::default();
        let mut it = Iteration::new(config, &mut memory);
        let mut x = [0.0];
        let mut residuals = Vec::new();
        for _ in 0..400 {
            let y = [-3.0 * x[0] + 1.0];
            residuals.push(it.residual(&x, &y));
            if residuals.last() <= Some(&config.tolerance) {
                break;
            }
            it.next_guess(&mut x, &y);
        }
        assert_eq!(it.restarts, 1, "{residuals:?}");
        assert!(
            residuals[1] > residuals[0],
            "it diverged first: {residuals:?}"
        );
        assert!((x[0] - 0.25).abs() < 1e-9, "{x:?} against 1 / 4");
    }

    #[test]
    fn reused_columns_start_the_next_step_closer() {
        // Two steps of the same linear map with another right-hand side: with reuse the second
        // step needs fewer iterations than the first.
        let config = ImplicitConfig {
            tolerance: 1e-10,
            ..ImplicitConfig::default()
        };
        let mut memory = Memory::default();
        let count = |b: f64, memory: &mut Memory| {
            let mut it = Iteration::new(config, memory);
            let mut x = vec![0.0, 0.0];
            for k in 1..100 {
                let y = vec![-4.0 * x[0] + 0.3 * x[1] + b, 0.1 * x[0] - 2.0 * x[1] - b];
                if it.residual(&x, &y) <= config.tolerance {
                    it.finish(&y);
                    return k;
                }
                it.next_guess(&mut x, &y);
            }
            panic!("no convergence");
        };
        let first = count(1.0, &mut memory);
        let second = count(2.0, &mut memory);
        assert!(second < first, "first {first}, second {second}");
    }
}
