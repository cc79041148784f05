//! Rollouts: integrate ṗ = u(p) from a start to the goal and measure the
//! path (DESIGN.md sections 7 and 8).
//!
//! The integrator is [`crate::ode`]'s Dormand–Prince 5(4). The state is
//! [x, y, C_native, C_flown, s, extra...]: the running costs
//! C_native = ∫ (Q + W(k)) dt (the thesis's functional, eq. 3.5) and
//! C_flown = ∫ (β|p-p0|² + ρ|u|²) dt (the common functional with the
//! controller's own, unclipped u), and the arc length s = ∫|u| dt, are
//! integrated with the path, to the same tolerance. `extra` carries the
//! online law's weights ŵ (see [`crate::thesis::online`]).
//!
//! A rollout stops
//! - at the goal, |p - p0| < goal_tolerance: reached; the crossing time is
//!   located on the step's dense output;
//! - at the time limit: not reached, "time limit at (x, y)";
//! - when the step budget (`max_steps` attempted steps) is spent: not
//!   reached, "step budget of n steps spent at (x, y)" (a stiff, circling
//!   or crawling field: the work is bounded whatever the policy does);
//! - when the wall budget (`wall_limit_s`) is spent: not reached, "wall
//!   budget ...", a backstop that makes the row machine-dependent, so the
//!   step budget is set to bind first;
//! - on a stall, |u| < stall_speed for stall_time seconds of simulated
//!   time: not reached, "stalled at (x, y)";
//! - on a stall in motion, for a field without extra states (autonomous):
//!   over the last stall_time seconds of simulated time the net
//!   displacement |p(t) - p(t - τ)| was below [`CIRCLING_RATIO`] of the arc
//!   length flown, ∫|u| dt over the same window: not reached, "circling
//!   at (x, y)". A field that chatters or circles on the spot moves at
//!   |u| > stall_speed and goes nowhere (five `energy` rows of
//!   experiments/forest_random.toml spent their whole step budget, 3 s
//!   each, within 0.2 mm); a path that crawls straight has net ≈ arc and
//!   is never stopped by it. Returning to within 1% of the arc to where it
//!   was is the mark of a closed orbit or a stiff fixed spot, from which
//!   an autonomous field does not leave;
//! - when the map fails (the integrator cannot step without leaving the
//!   map's domain) or the path leaves the free space: not reached, with
//!   the place.
//!
//! A supervised flow (a learned actor: [`Policy::supervised_fallback`]) is not
//! stopped by a stall or an orbit: the stall (L, the harmonic potential,
//! has not fallen by PROGRESS in WINDOW seconds and the path went nowhere)
//! or the circling rule lowers its cap on L ([`supervision`]) and the
//! integrator starts afresh from there, with the rest of the step budget.
//! The other rules, budgets included, end it as any rollout.
//!
//! Clearance is checked at every accepted step and at three interior points
//! of each step (dense output); `cost` is J_path (DESIGN.md section 8) of
//! the polyline through all those points.

use crate::field::controller::{Controller, Policy};
use crate::cost::path_cost;
use crate::ode::{integrate, Control, OdeError, OdeOptions, Step};
use hapf_proto::geometry::Point;
use hapf_proto::job::{CostParams, RolloutParams};
use hapf_proto::workspace::Workspace;
use nalgebra::{DVector, Vector2};
use crate::field::supervision;
use std::cell::Cell;
use std::time::Instant;

/// A closed-loop vector field ṗ = u(p, extra), with its running cost.
///
/// Why a trait: the policy rollouts (harmonic, offline) and the online law
/// share every stopping rule and measurement; they differ only in u and in
/// the extra states (ŵ) that the online law carries.
pub trait Flow: Sync {
    /// Initial values of the extra states (empty by default).
    fn extra_init(&self) -> Vec<f64> {
        Vec::new()
    }
    /// u, the running native cost Q + W(k), and d(extra)/dt written into
    /// `extra_dot`; None where the map is not valid at p.
    fn eval(&self, p: Vector2<f64>, extra: &[f64], extra_dot: &mut [f64]) -> Option<(Vector2<f64>, f64)>;
    /// [`Flow::eval`] under a cap C on the harmonic potential
    /// ([`supervision`]; C = +∞ is `eval` itself). The default ignores the
    /// cap: only a supervised flow has one.
    fn eval_capped(&self, p: Vector2<f64>, extra: &[f64], extra_dot: &mut [f64], _cap: f64) -> Option<(Vector2<f64>, f64)> {
        self.eval(p, extra, extra_dot)
    }
    /// For a supervised flow, the harmonic potential L(p) that measures its
    /// progress; None (the default) for the others, whose rollouts the
    /// supervision never touches.
    fn potential(&self, _p: Vector2<f64>) -> Option<f64> {
        None
    }
}

/// ṗ = P(p) k(p) for a fixed policy k: the thesis's `harmonic` and
/// `offline`, and the learned actors (whose policy has a
/// [`Policy::supervised_fallback`]), supervised below a cap on the
/// harmonic potential once they stall.
pub struct PolicyFlow<'a, P: Policy> {
    pub ctl: &'a Controller<'a>,
    pub policy: &'a P,
}

impl<P: Policy> Flow for PolicyFlow<'_, P> {
    fn eval(&self, p: Vector2<f64>, extra: &[f64], extra_dot: &mut [f64]) -> Option<(Vector2<f64>, f64)> {
        self.eval_capped(p, extra, extra_dot, f64::INFINITY)
    }

    fn eval_capped(&self, p: Vector2<f64>, _extra: &[f64], _extra_dot: &mut [f64], cap: f64) -> Option<(Vector2<f64>, f64)> {
        let frame = self.ctl.frame(p)?;
        let mut k = self.policy.gains(self.ctl, &frame);
        if let Some(kh) = cap.is_finite().then(|| self.policy.supervised_fallback(&frame)).flatten() {
            let kappa = supervision::strength(supervision::potential(self.ctl, &frame), cap);
            k = supervision::guard(&frame, k, &kh, kappa);
        }
        Some((&frame.pm * &k, self.ctl.running_cost(&frame, &k)))
    }

    /// Asked once at the start (an unsupervised rollout is never asked
    /// again) and at each accepted step of a supervised one.
    fn potential(&self, p: Vector2<f64>) -> Option<f64> {
        let frame = self.ctl.frame(p)?;
        self.policy.supervised_fallback(&frame)?;
        Some(supervision::potential(self.ctl, &frame))
    }
}

/// Why the closed loop cannot be evaluated at y: the map is invalid there,
/// or the dynamics (velocity, costs, online weights) are not finite.
fn start_problem(rhs: &impl Fn(f64, &DVector<f64>) -> Option<DVector<f64>>, y: &DVector<f64>) -> &'static str {
    match rhs(0.0, y) {
        None => "the map is not valid there",
        Some(f) if f.iter().any(|v| !v.is_finite()) => "the closed-loop dynamics are not finite there (an overflow in the cost or the adaptive law?)",
        Some(_) => "the dynamics are finite there but no step could be taken",
    }
}

/// Why the integrator could not step on from y, an accepted state: it
/// looks along the velocity there for the nearest point where the closed
/// loop cannot be evaluated, from 1 nm out to 1 cm ahead. Found, that is the
/// map's validity ending (within about a panel length of a wall the panel
/// map may fold, DESIGN.md section 2), and the reason says how close to
/// the wall; not found, the field changes too abruptly there for the step
/// control (issue 28: a reason that says which).
fn stuck_cause(rhs: &impl Fn(f64, &DVector<f64>) -> Option<DVector<f64>>, ws: &Workspace, y: &DVector<f64>) -> String {
    let p = pos(y);
    let clearance = ws.clearance([p.x, p.y]);
    let ahead = rhs(0.0, y).map(|f| Vector2::new(f[X], f[X + 1])).filter(|u| u.norm() > 0.0 && u.iter().all(|v| v.is_finite()));
    let invalid_at = ahead.and_then(|u| {
        let dir = u / u.norm();
        (2..=9).rev().map(|e| 10f64.powi(-e)).find(|&s| {
            let mut z = y.clone();
            z[X] += s * dir.x;
            z[X + 1] += s * dir.y;
            rhs(0.0, &z).is_none()
        })
    });
    match invalid_at {
        Some(s) => format!(
            "the harmonic map is not valid {s:.0e} m ahead, {:.1} mm from the nearest wall (the panel map folds within about a panel length of a wall: finer panels there, [map], would let the field on)",
            1e3 * clearance
        ),
        None if ahead.is_none() => "the closed-loop dynamics are not finite there".into(),
        None => format!("the field changes too abruptly there for the step control ({:.1} mm from the nearest wall)", 1e3 * clearance),
    }
}

/// What a rollout measured.
#[derive(Debug, Clone, PartialEq)]
pub struct Rollout {
    pub reached: bool,
    /// Empty when reached; otherwise why and where it stopped.
    pub reason: String,
    /// The integration broke down (the map was invalid, or the dynamics or
    /// the costs became non-finite): a numerical failure, not merely a run
    /// that stopped short of the goal (a stall or the time limit).
    pub numerical_failure: bool,
    /// J_path of the flown polyline.
    pub cost: f64,
    pub cost_flown: f64,
    pub cost_native: f64,
    pub path_length: f64,
    pub min_clearance: f64,
    pub final_distance: f64,
    pub max_speed: f64,
    pub sim_time: f64,
    /// Attempted integrator steps (accepted and rejected).
    pub steps: u64,
    /// Evaluations of the closed loop u(p) by the integrator: at most
    /// 6·steps + 2 (each attempt costs at most six stages; the first
    /// derivative and the starting-step probe two more). The rollout's own
    /// probes for a reason (the speed at the end) are not counted.
    pub rhs_evals: u64,
    /// (t, x, y), decimated to at most [`MAX_OUTPUT_POINTS`].
    pub points: Vec<[f64; 3]>,
    /// The extra states at the end (the online law's final ŵ).
    pub extra_final: Vec<f64>,
}

/// The most trajectory points a rollout returns.
pub const MAX_OUTPUT_POINTS: usize = 2000;

/// State layout.
const X: usize = 0;
const NATIVE: usize = 2;
const FLOWN: usize = 3;
const LENGTH: usize = 4;
const EXTRA: usize = 5;

/// Interior points of each step where clearance and the path are sampled.
const SUBSTEPS: usize = 4;

fn at(p: Vector2<f64>) -> String {
    format!("({:.4}, {:.4})", p.x, p.y)
}

fn pos(y: &DVector<f64>) -> Vector2<f64> {
    Vector2::new(y[X], y[X + 1])
}

/// The stall in motion (module doc): net displacement over the last
/// stall_time seconds below this share of the arc length flown.
pub const CIRCLING_RATIO: f64 = 0.01;

/// A supervised rollout's progress: the flow's potential L, the least L
/// seen (by PROGRESS steps) and when, and (t, p, arc length) at the
/// accepted steps of the last WINDOW seconds and one before.
struct Progress<'a> {
    flow: &'a dyn Flow,
    best: f64,
    since: f64,
    recent: std::collections::VecDeque<(f64, Vector2<f64>, f64)>,
}

/// The bookkeeping of the step callback.
struct Monitor<'a> {
    ws: &'a Workspace,
    goal: Vector2<f64>,
    rp: &'a RolloutParams,
    /// (t, p) along the path, at every sub-point.
    path: Vec<(f64, Vector2<f64>)>,
    min_clearance: f64,
    max_speed: f64,
    slow_since: Option<f64>,
    /// (t, p, arc length) at the accepted steps of the last stall_time
    /// seconds and one before; None for a field with extra states.
    recent: Option<std::collections::VecDeque<(f64, Vector2<f64>, f64)>>,
    /// When the rollout started, for the wall budget.
    started: Instant,
    /// Stop, unreached, once the flown cost C_flown passes this.
    cost_cap: f64,
    /// Set when the callback stops: the final state (interpolated at the
    /// goal crossing) and the reason (empty when reached).
    stop: Option<(DVector<f64>, f64, String)>,
    /// A supervised flow's progress ([`supervision`]); None for the others.
    progress: Option<Progress<'a>>,
    /// Set when the callback stops for a supervised stall: L there.
    stalled_at: Option<f64>,
}

impl Monitor<'_> {
    /// The first time in [ta, tb] where |p - p0| < ε, by bisection on the
    /// dense output (|p(ta) - p0| ≥ ε, |p(tb) - p0| < ε).
    fn goal_crossing(&self, step: &Step, mut ta: f64, mut tb: f64) -> f64 {
        for _ in 0..60 {
            let tm = 0.5 * (ta + tb);
            if (pos(&step.interpolate(tm)) - self.goal).norm() < self.rp.goal_tolerance {
                tb = tm;
            } else {
                ta = tm;
            }
            if tb - ta <= 1e-12 * tb.abs().max(1.0) {
                break;
            }
        }
        tb
    }

    /// A supervised flow's stall ([`supervision`]): over the last WINDOW
    /// seconds L has not fallen by PROGRESS and the path went nowhere, its
    /// net displacement below NET_SHARE of the arc flown or below MIN_NET. Sets `stalled_at`
    /// to L there.
    fn supervised_stall(&mut self, step: &Step) -> bool {
        let Some(pr) = self.progress.as_mut() else { return false };
        let (t1, p1, s1) = (step.t1, pos(step.y1), step.y1[LENGTH]);
        let Some(l) = pr.flow.potential(p1) else { return false };
        pr.recent.push_back((t1, p1, s1));
        while pr.recent.len() > 2 && t1 - pr.recent[1].0 >= supervision::WINDOW {
            pr.recent.pop_front();
        }
        if l < pr.best - supervision::PROGRESS || !pr.best.is_finite() {
            (pr.best, pr.since) = (l, t1);
            return false;
        }
        let Some(&(t0, p0, s0)) = pr.recent.front() else { return false };
        let net = (p1 - p0).norm();
        let went_nowhere = net <= supervision::NET_SHARE * (s1 - s0) || net < supervision::MIN_NET;
        if t1 - pr.since < supervision::WINDOW || t1 - t0 < supervision::WINDOW || !went_nowhere {
            return false;
        }
        self.stalled_at = Some(l);
        true
    }

    /// After the cap was lowered: the stall clocks start again at t.
    fn restart(&mut self, t: f64) {
        self.slow_since = None;
        if let Some(r) = self.recent.as_mut() {
            r.clear();
        }
        if let Some(pr) = self.progress.as_mut() {
            (pr.best, pr.since) = (f64::INFINITY, t);
            pr.recent.clear();
        }
    }

    fn on_step(&mut self, step: &Step) -> Control {
        let mut t_prev = step.t0;
        for j in 1..=SUBSTEPS {
            let t = step.t0 + (step.t1 - step.t0) * j as f64 / SUBSTEPS as f64;
            let y = if j == SUBSTEPS { step.y1.clone() } else { step.interpolate(t) };
            let p = pos(&y);
            if (p - self.goal).norm() < self.rp.goal_tolerance {
                let tc = self.goal_crossing(step, t_prev, t);
                let yc = step.interpolate(tc);
                self.record(tc, pos(&yc));
                self.stop = Some((yc, tc, String::new()));
                return Control::Stop;
            }
            self.record(t, p);
            if self.min_clearance <= 0.0 {
                self.stop = Some((y, t, format!("left the free space at {}", at(p))));
                return Control::Stop;
            }
            t_prev = t;
        }
        if step.y1[FLOWN] > self.cost_cap {
            self.stop = Some((
                step.y1.clone(),
                step.t1,
                format!("abandoned at {}: its cost passed {:.4}, the cap it was given", at(pos(step.y1)), self.cost_cap),
            ));
            return Control::Stop;
        }
        let speed = Vector2::new(step.f1[X], step.f1[X + 1]).norm();
        self.max_speed = self.max_speed.max(speed);
        if self.supervised_stall(step) {
            return Control::Stop;
        }
        if speed < self.rp.stall_speed {
            let since = *self.slow_since.get_or_insert(step.t0);
            if step.t1 - since >= self.rp.stall_time {
                let reason = format!(
                    "stalled at {}, {:.3} m from the goal: |u| < {:e} m/s for {} s, a false equilibrium (saddle or local minimum) of the field",
                    at(pos(step.y1)),
                    (pos(step.y1) - self.goal).norm(),
                    self.rp.stall_speed,
                    self.rp.stall_time
                );
                self.stop = Some((step.y1.clone(), step.t1, reason));
                return Control::Stop;
            }
        } else {
            self.slow_since = None;
        }
        if let Some(reason) = self.circling(step) {
            // A supervised flow's wider orbit (one the WINDOW test above
            // missed) lowers its cap too, instead of ending the rollout.
            if let Some(l) = self.progress.as_ref().and_then(|pr| pr.flow.potential(pos(step.y1))) {
                self.stalled_at = Some(l);
                return Control::Stop;
            }
            self.stop = Some((step.y1.clone(), step.t1, reason));
            return Control::Stop;
        }
        let wall = self.started.elapsed().as_secs_f64();
        if wall > self.rp.wall_limit_s {
            let reason = format!(
                "wall budget of {} s spent at {} after {:.4} s of simulated time, {:.3} m from the goal (a slow field or a loaded machine; this row depends on the machine)",
                self.rp.wall_limit_s,
                at(pos(step.y1)),
                step.t1,
                (pos(step.y1) - self.goal).norm()
            );
            self.stop = Some((step.y1.clone(), step.t1, reason));
            return Control::Stop;
        }
        Control::Continue
    }

    /// The stall in motion (module doc), checked at each accepted step.
    fn circling(&mut self, step: &Step) -> Option<String> {
        let tau = self.rp.stall_time;
        let recent = self.recent.as_mut()?;
        let (t1, p1, s1) = (step.t1, pos(step.y1), step.y1[LENGTH]);
        recent.push_back((t1, p1, s1));
        while recent.len() > 2 && t1 - recent[1].0 >= tau {
            recent.pop_front();
        }
        let &(t0, p0, s0) = recent.front()?;
        let (net, arc) = ((p1 - p0).norm(), s1 - s0);
        (t1 - t0 >= tau && arc > 0.0 && net < CIRCLING_RATIO * arc).then(|| {
            format!(
                "circling at {}, {:.3} m from the goal: it moved {net:.2e} m net while flying {arc:.2e} m in the last {:.4} s, a closed orbit or stiff fixed spot of the field",
                at(p1),
                (p1 - self.goal).norm(),
                t1 - t0
            )
        })
    }

    fn record(&mut self, t: f64, p: Vector2<f64>) {
        self.min_clearance = self.min_clearance.min(self.ws.clearance([p.x, p.y]));
        self.path.push((t, p));
    }
}

/// Every k-th point and the last, so that at most `max` remain.
fn decimate(path: &[(f64, Vector2<f64>)], max: usize) -> Vec<[f64; 3]> {
    let stride = path.len().div_ceil(max.max(2) - 1).max(1);
    let mut out: Vec<[f64; 3]> = path.iter().step_by(stride).map(|(t, p)| [*t, p.x, p.y]).collect();
    if let Some((t, p)) = path.last() {
        if !(path.len() - 1).is_multiple_of(stride) {
            out.push([*t, p.x, p.y]);
        }
    }
    out
}

/// Integrates the flow from `start` until a stopping rule fires, and
/// measures the path.
pub fn rollout(flow: &dyn Flow, ws: &Workspace, start: Point, goal: Point, cost: &CostParams, rp: &RolloutParams) -> Rollout {
    rollout_capped(flow, ws, start, goal, cost, rp, f64::INFINITY)
}

/// [`rollout`], abandoned (unreached, "abandoned at ...") as soon as the
/// flown cost C_flown passes `cost_cap`. Training's selection rollouts use
/// it: a candidate policy that is already dearer than the best one seen
/// from that start cannot be kept for it, so the rest of its path is
/// wasted work.
pub fn rollout_capped(flow: &dyn Flow, ws: &Workspace, start: Point, goal: Point, cost: &CostParams, rp: &RolloutParams, cost_cap: f64) -> Rollout {
    let p0 = Vector2::new(goal[0], goal[1]);
    let extra0 = flow.extra_init();
    let m = extra0.len();
    let mut y0 = DVector::zeros(EXTRA + m);
    y0[X] = start[0];
    y0[X + 1] = start[1];
    for (i, v) in extra0.iter().enumerate() {
        y0[EXTRA + i] = *v;
    }
    let (beta, rho) = (cost.beta, cost.rho);
    let evals = Cell::new(0u64);
    // The supervision's cap C on the potential (+∞ until a stall).
    let cap = Cell::new(f64::INFINITY);
    let rhs = |_t: f64, y: &DVector<f64>| -> Option<DVector<f64>> {
        evals.set(evals.get() + 1);
        let p = pos(y);
        let mut dy = DVector::zeros(y.len());
        let (u, native) = {
            let (head, tail) = dy.as_mut_slice().split_at_mut(EXTRA);
            let r = flow.eval_capped(p, &y.as_slice()[EXTRA..], tail, cap.get())?;
            head[X] = r.0.x;
            head[X + 1] = r.0.y;
            r
        };
        dy[NATIVE] = native;
        dy[FLOWN] = beta * (p - p0).norm_squared() + rho * u.norm_squared();
        dy[LENGTH] = u.norm();
        Some(dy)
    };
    let start_p = pos(&y0);
    let mut mon = Monitor {
        ws,
        goal: p0,
        rp,
        path: vec![(0.0, start_p)],
        min_clearance: ws.clearance(start),
        max_speed: 0.0,
        slow_since: None,
        recent: extra0.is_empty().then(std::collections::VecDeque::new),
        started: Instant::now(),
        cost_cap,
        stop: None,
        progress: flow.potential(start_p).map(|_| Progress { flow, best: f64::INFINITY, since: 0.0, recent: Default::default() }),
        stalled_at: None,
    };
    let max_steps = usize::try_from(rp.max_steps).unwrap_or(usize::MAX);
    // The last field says whether the integration broke down (a numerical
    // failure) rather than stopping short of the goal for a stated reason.
    let mut integrator_evals = 0;
    let (y_end, t_end, reason, steps, numerical_failure) = if (start_p - p0).norm() < rp.goal_tolerance {
        (y0.clone(), 0.0, String::new(), 0, false)
    } else {
        // Steps spent before the last restart (a supervised stall lowers
        // the cap, which changes the field: the integrator starts afresh
        // from the stalled state, with the rest of the step budget).
        let (mut used, mut t0, mut ys) = (0usize, 0.0, y0.clone());
        let integrated = loop {
            let opts = OdeOptions { max_steps: max_steps - used, ..OdeOptions::new(rp.rtol, rp.atol) };
            let out = integrate(&rhs, t0, ys.clone(), rp.time_limit, &opts, |s| mon.on_step(s));
            match (out, mon.stalled_at.take()) {
                (Ok(o), Some(l)) => {
                    used += o.accepted + o.rejected;
                    cap.set(cap.get().min(l) - supervision::DROP);
                    mon.restart(o.t);
                    (t0, ys) = (o.t, o.y);
                }
                (out, _) => break out,
            }
        };
        integrator_evals = evals.get();
        match integrated {
            Ok(out) => match mon.stop.take() {
                Some((y, t, reason)) => (y, t, reason, used + out.accepted + out.rejected, false),
                None => {
                    let speed = rhs(out.t, &out.y).map_or(f64::NAN, |f| Vector2::new(f[X], f[X + 1]).norm());
                    let reason = format!(
                        "time limit at {} after {} s, {:.3} m from the goal, moving at {:.2e} m/s (a slow field, as near the outer boundary where |u| vanishes)",
                        at(pos(&out.y)),
                        rp.time_limit,
                        (pos(&out.y) - p0).norm(),
                        speed
                    );
                    (out.y, out.t, reason, used + out.accepted + out.rejected, false)
                }
            },
            Err(OdeError::TooManySteps { t, y }) => {
                // A stated stop, not a breakdown: the field was integrable
                // but too slow, stiff or circling to arrive within the budget.
                let speed = rhs(t, &y).map_or(f64::NAN, |f| Vector2::new(f[X], f[X + 1]).norm());
                let reason = format!(
                    "step budget of {} steps spent at {} after {t:.4} s of simulated time, {:.3} m from the goal, moving at {speed:.2e} m/s (a stiff, circling or crawling field)",
                    rp.max_steps,
                    at(pos(&y)),
                    (pos(&y) - p0).norm()
                );
                // Only the recorded path is kept; the state is the last accepted one.
                (y, t, reason, max_steps, false)
            }
            Err(OdeError::StepTooSmall { t, y }) => {
                let reason = if t == 0.0 && y == y0 {
                    format!("the integrator could not leave the start {}: {}", at(pos(&y)), start_problem(&rhs, &y))
                } else {
                    format!("the integrator could not step on near {} at t = {t:.4} s: {}", at(pos(&y)), stuck_cause(&rhs, ws, &y))
                };
                (y, t, reason, 0, true)
            }
            Err(OdeError::NotFinite { t, y }) => {
                let reason = format!("at the start {}: {}", at(pos(&y)), start_problem(&rhs, &y));
                (y, t, reason, 0, true)
            }
        }
    };
    let polyline: Vec<Point> = mon.path.iter().map(|(_, p)| [p.x, p.y]).collect();
    let final_p = pos(&y_end);
    // The speed at the start counts too.
    let mut scratch = vec![0.0; m];
    let start_speed = flow.eval(start_p, &extra0, &mut scratch).map_or(0.0, |(u, _)| u.norm());
    Rollout {
        reached: reason.is_empty(),
        numerical_failure,
        reason,
        cost: path_cost(cost, goal, &polyline),
        cost_flown: y_end[FLOWN],
        cost_native: y_end[NATIVE],
        path_length: y_end[LENGTH],
        min_clearance: mon.min_clearance,
        final_distance: (final_p - p0).norm(),
        max_speed: mon.max_speed.max(start_speed),
        sim_time: t_end,
        steps: steps as u64,
        rhs_evals: integrator_evals,
        points: decimate(&mon.path, MAX_OUTPUT_POINTS),
        extra_final: y_end.as_slice()[EXTRA..].to_vec(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::field::controller::synthetic::DiskMap;
    use crate::field::controller::Harmonic;

    /// A 256-gon inscribed in the disk of radius 5 (the synthetic map's domain).
    fn disk_ws() -> Workspace {
        hapf_proto::fixtures::disk(256)
    }

    const COST: CostParams = CostParams { beta: 1.0, rho: 1.0, u_max: 1.0 };

    fn rp() -> RolloutParams {
        RolloutParams::DEFAULT
    }

    /// u = -c (p - p0): a closed form to check the measurements against.
    struct Linear {
        c: f64,
        goal: Vector2<f64>,
    }
    impl Flow for Linear {
        fn eval(&self, p: Vector2<f64>, _: &[f64], _: &mut [f64]) -> Option<(Vector2<f64>, f64)> {
            Some((-(p - self.goal) * self.c, (p - self.goal).norm_squared()))
        }
    }

    #[test]
    fn linear_flow_measurements_match_closed_forms() {
        // p(t) = p0 + d e^{-ct}, |d| = R: reaches ε at t* = ln(R/ε)/c; path
        // length R - ε; ∫Q dt = (R² - ε²)/(2c); ∫(Q + |u|²) = (1 + c²)(R² - ε²)/(2c).
        let ws = disk_ws();
        let goal = Vector2::new(1.0, 0.0);
        let (c, r, eps): (f64, f64, f64) = (0.05, 3.0, 1e-2);
        let out = rollout(&Linear { c, goal }, &ws, [1.0, 3.0], [1.0, 0.0], &COST, &rp());
        assert!(out.reached, "{}", out.reason);
        let t_star = (r / eps).ln() / c;
        assert!((out.sim_time - t_star).abs() < 1e-5 * t_star, "{} vs {t_star}", out.sim_time);
        assert!((out.path_length - (r - eps)).abs() < 1e-6);
        let native = (r * r - eps * eps) / (2.0 * c);
        assert!((out.cost_native - native).abs() < 1e-5 * native);
        assert!((out.cost_flown - (1.0 + c * c) * native).abs() < 1e-5 * native);
        assert!((out.final_distance - eps).abs() < 1e-9);
        assert!((out.max_speed - c * r).abs() < 1e-12);
        assert!((out.min_clearance - ws.clearance([1.0, 3.0])).abs() < 1e-12);
        // J_path of the straight segment from r = 3 to 0.01 (uncapped
        // branch until r = 1, then the capped one): ∫_ε^1 2r dr + ∫_1^3 (r² + 1) dr.
        let jp = (1.0 - eps * eps) + (27.0 - 1.0) / 3.0 + 2.0;
        assert!((out.cost - jp).abs() < 1e-6, "{} vs {jp}", out.cost);
        assert!(out.points.len() <= MAX_OUTPUT_POINTS && out.points[0] == [0.0, 1.0, 3.0]);
    }

    #[test]
    fn time_limit_and_stall_are_not_reached_with_the_place() {
        let ws = disk_ws();
        let goal = Vector2::new(1.0, 0.0);
        let mut p = rp();
        p.time_limit = 10.0;
        let out = rollout(&Linear { c: 0.05, goal }, &ws, [1.0, 3.0], [1.0, 0.0], &COST, &p);
        assert!(!out.reached && out.reason.starts_with("time limit at ("), "{}", out.reason);
        assert!((out.sim_time - 10.0).abs() < 1e-12);
        // A false equilibrium at (1, 2): the flow converges there and stalls.
        let out = rollout(&Linear { c: 0.5, goal: Vector2::new(1.0, 2.0) }, &ws, [1.0, 3.0], [1.0, 0.0], &COST, &rp());
        assert!(!out.reached && out.reason.starts_with("stalled at (1.0000, 2.0000)"), "{}", out.reason);
    }

    /// A deliberately bad field: a fast rotation about the goal with a slow
    /// pull, u = -c(p - p0) + ω J(p - p0) (J the quarter turn). It is
    /// smooth and safe, but would need ~ω·T/(2π) turns, millions of steps,
    /// to reach the time limit.
    struct Circling {
        c: f64,
        omega: f64,
        goal: Vector2<f64>,
    }
    impl Flow for Circling {
        fn eval(&self, p: Vector2<f64>, _: &[f64], _: &mut [f64]) -> Option<(Vector2<f64>, f64)> {
            let d = p - self.goal;
            Some((-d * self.c + Vector2::new(-d.y, d.x) * self.omega, d.norm_squared()))
        }
    }

    #[test]
    fn a_circling_field_ends_at_the_step_budget_with_bounded_evaluations() {
        let ws = disk_ws();
        let flow = Circling { c: 1e-4, omega: 50.0, goal: Vector2::new(0.0, 0.0) };
        let mut p = rp();
        p.max_steps = 2000;
        // With no stall window, only the budget can end it (the stall in
        // motion has its own test).
        p.stall_time = f64::INFINITY;
        let out = rollout(&flow, &ws, [2.0, 0.0], [0.0, 0.0], &COST, &p);
        assert!(!out.reached && !out.numerical_failure, "{}", out.reason);
        assert!(out.reason.starts_with("step budget of 2000 steps spent at ("), "{}", out.reason);
        assert_eq!(out.steps, 2000);
        assert!(out.rhs_evals <= 6 * 2000 + 2 && out.rhs_evals >= 2000, "{}", out.rhs_evals);
        // It stopped far short of the time limit: the budget, not T, bound it.
        assert!(out.sim_time < p.time_limit / 10.0, "{}", out.sim_time);
        // The default budget binds too, at its own count.
        let out = rollout(&flow, &ws, [2.0, 0.0], [0.0, 0.0], &COST, &RolloutParams { stall_time: f64::INFINITY, ..rp() });
        assert_eq!(out.steps, RolloutParams::DEFAULT.max_steps);
        assert!(out.rhs_evals <= 6 * RolloutParams::DEFAULT.max_steps + 2);
    }

    /// [`Circling`] with one inert extra state: not autonomous, as the
    /// online law's flow is not.
    struct CirclingWithExtra(Circling);
    impl Flow for CirclingWithExtra {
        fn extra_init(&self) -> Vec<f64> {
            vec![0.0]
        }
        fn eval(&self, p: Vector2<f64>, e: &[f64], d: &mut [f64]) -> Option<(Vector2<f64>, f64)> {
            d[0] = 0.0;
            self.0.eval(p, e, d)
        }
    }

    #[test]
    fn a_field_circling_on_the_spot_stops_after_one_stall_window_and_a_crawl_does_not() {
        let ws = disk_ws();
        let goal = Vector2::new(0.0, 0.0);
        // Orbiting at radius 2 with |u| = 100 m/s, spiralling in at 1e-4/s:
        // the net displacement over any 10 s is under 1% of the 1,000 m flown.
        let flow = Circling { c: 1e-4, omega: 50.0, goal };
        let out = rollout(&flow, &ws, [2.0, 0.0], [0.0, 0.0], &COST, &rp());
        assert!(!out.reached && !out.numerical_failure, "{}", out.reason);
        assert!(out.reason.starts_with("circling at ("), "{}", out.reason);
        let tau = rp().stall_time;
        assert!(out.sim_time >= tau && out.sim_time < tau + 1.0, "stopped at t = {}", out.sim_time);
        assert!(out.steps < rp().max_steps / 4, "{} steps", out.steps);
        // A wide slow spiral (net displacement over 10 s far above 1% of the
        // arc: a period of 63 s) is not a stall: it reaches the goal.
        let spiral = Circling { c: 0.05, omega: 0.1, goal };
        let out = rollout(&spiral, &ws, [2.0, 0.0], [0.0, 0.0], &COST, &rp());
        assert!(out.reached, "{}", out.reason);
        // A straight crawl at 1e-5 m/s (above the stall speed) runs to the time limit.
        let crawl = Linear { c: 5e-6, goal: Vector2::new(1.0, 0.0) };
        let out = rollout(&crawl, &ws, [1.0, 3.0], [1.0, 0.0], &COST, &rp());
        assert!(out.reason.starts_with("time limit at ("), "{}", out.reason);
        // With extra states (the online law) the rule is off: the budget ends it.
        let out = rollout(&CirclingWithExtra(flow), &ws, [2.0, 0.0], [0.0, 0.0], &COST, &rp());
        assert!(out.reason.starts_with("step budget of "), "{}", out.reason);
    }

    #[test]
    fn the_wall_budget_ends_a_rollout_with_its_reason() {
        let ws = disk_ws();
        let mut p = rp();
        p.wall_limit_s = 1e-12;
        let out = rollout(&Linear { c: 0.05, goal: Vector2::new(1.0, 0.0) }, &ws, [1.0, 3.0], [1.0, 0.0], &COST, &p);
        assert!(!out.reached && !out.numerical_failure);
        assert!(out.reason.starts_with("wall budget of ") && out.reason.contains(" s spent at ("), "{}", out.reason);
        assert_eq!(out.steps, 1, "the first accepted step already passes the budget");
    }

    #[test]
    fn a_cost_cap_abandons_a_rollout_once_its_cost_passes_it() {
        let ws = disk_ws();
        let goal = Vector2::new(1.0, 0.0);
        let full = rollout(&Linear { c: 0.05, goal }, &ws, [1.0, 3.0], [1.0, 0.0], &COST, &rp());
        assert!(full.reached);
        let cap = 0.5 * full.cost_flown;
        let out = rollout_capped(&Linear { c: 0.05, goal }, &ws, [1.0, 3.0], [1.0, 0.0], &COST, &rp(), cap);
        assert!(!out.reached && out.reason.starts_with("abandoned at ("), "{}", out.reason);
        assert!(out.cost_flown > cap && out.cost_flown < full.cost_flown);
        assert!(out.steps < full.steps);
        // A cap above the full cost changes nothing.
        assert_eq!(rollout_capped(&Linear { c: 0.05, goal }, &ws, [1.0, 3.0], [1.0, 0.0], &COST, &rp(), 2.0 * full.cost_flown), full);
    }

    #[test]
    fn leaving_the_map_is_reported_not_a_panic() {
        // Flow pushing outward: the synthetic map ends at |p| = 5.
        struct Out(DiskMap);
        impl Flow for Out {
            fn eval(&self, p: Vector2<f64>, _: &[f64], _: &mut [f64]) -> Option<(Vector2<f64>, f64)> {
                use crate::field::controller::PlaneMap;
                self.0.f_and_jf_inv(p)?;
                Some((Vector2::new(1.0, 0.0), 0.0))
            }
        }
        let ws = disk_ws();
        let out = rollout(&Out(DiskMap { radius: 5.0, obstacles: vec![] }), &ws, [0.0, 0.0], [0.0, -3.0], &COST, &rp());
        assert!(!out.reached && out.numerical_failure);
        assert!(out.reason.contains("free space") || (out.reason.contains("map is not valid") && out.reason.contains("m ahead")), "{}", out.reason);
    }

    #[test]
    fn harmonic_rollout_on_the_synthetic_disk_reaches_the_goal_safely() {
        let m = DiskMap { radius: 5.0, obstacles: vec![] };
        let ctl = Controller::new(&m, [1.0, 1.0], &COST, 1.0).unwrap();
        let ws = disk_ws();
        let flow = PolicyFlow { ctl: &ctl, policy: &Harmonic };
        for start in [[-4.0, 0.0], [0.0, 4.0], [3.0, -3.0]] {
            let out = rollout(&flow, &ws, start, [1.0, 1.0], &COST, &rp());
            assert!(out.reached, "{}", out.reason);
            assert!(out.min_clearance > 0.0);
            // W ≡ 0 along the harmonic controller: native cost is ∫Q dt.
            assert!(out.cost_native > 0.0 && out.cost.is_finite());
            assert!(out.max_speed <= 1.0 + 1e-12);
        }
    }

    #[test]
    fn decimation_keeps_ends_and_bound() {
        let path: Vec<(f64, Vector2<f64>)> = (0..10_001).map(|i| (i as f64, Vector2::new(i as f64, 0.0))).collect();
        let d = decimate(&path, 2000);
        assert!(d.len() <= 2000 && d.len() > 1000);
        assert_eq!(d[0][0], 0.0);
        assert_eq!(d.last().unwrap()[0], 10_000.0);
        assert_eq!(decimate(&path[..5], 2000).len(), 5);
    }
}
