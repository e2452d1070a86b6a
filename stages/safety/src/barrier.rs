//! The barrier rows of the CBF-QP: one linear constraint on the command u = (v, w) per
//! obstacle, wall, vortex core and nearby vehicle.
//!
//! A plain distance barrier on the vehicle's position never involves the yaw rate (it can only
//! brake), so the barrier is put on a look-ahead point q = p + l (cos psi, sin psi), whose
//! velocity is q_dot = v e + l w n + V_c with e = (cos psi, sin psi), n = (-sin psi, cos psi):
//! the unicycle acts on q like a single integrator. For a hazard with barrier h(q) >= 0 the
//! condition h_dot >= -gain h is linear in u. Radii are inflated by l, so that keeping q out
//! keeps the vehicle out. Vortex cores are kept out on the current field itself: the speed at
//! q stays below the safe current less a margin.

use mmots_sim::{Action, Env};
use nalgebra::Vector2;

use crate::config::FilterConfig;

/// One constraint `a . (v, w) <= b`, scaled so that `a` is a unit-ish direction.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Row {
    /// Coefficients of v and w.
    pub a: [f64; 2],
    /// Right-hand side.
    pub b: f64,
}

impl Row {
    /// Whether `u` satisfies the row.
    #[inline]
    pub fn holds(&self, u: Action) -> bool {
        self.a[0] * u.v + self.a[1] * u.w <= self.b + 1e-12
    }
}

fn unit(psi: f64) -> (Vector2<f64>, Vector2<f64>) {
    let (s, c) = psi.sin_cos();
    (Vector2::new(c, s), Vector2::new(-s, c))
}

/// The look-ahead point of agent `i`.
pub fn lookahead(env: &Env, i: usize, l: f64) -> Vector2<f64> {
    let st = env.state(i);
    st.position() + unit(st.heading()).0 * l
}

/// The rows for agent `i` (written into `rows`).
pub fn rows(env: &Env, i: usize, cfg: &FilterConfig, clearance: f64, rows: &mut Vec<Row>) {
    rows.clear();
    let l = cfg.lookahead;
    let st = env.state(i);
    let (e, n) = unit(st.heading());
    let q = st.position() + e * l;
    let drift = env.measured_current(i);
    let alpha = cfg.gain;
    // A circle centred at `o` with inflated radius `rho`, which moves at `o_dot`.
    let mut circle = |o: Vector2<f64>, rho: f64, o_dot: Vector2<f64>| {
        let d = q - o;
        let dist = d.norm();
        if dist - rho > cfg.range || dist < 1e-9 {
            return;
        }
        let dh = d / dist;
        let h = dist * dist - rho * rho;
        // h_dot = 2 d . (G u + V_c - o_dot) >= -alpha h, divided by 2 |d|.
        rows.push(Row { a: [-dh.dot(&e), -l * dh.dot(&n)], b: alpha * h / (2.0 * dist) + dh.dot(&(drift - o_dot)) });
    };
    let cfgs = env.config();
    for o in &cfgs.obstacles {
        circle(Vector2::new(o.x, o.y), o.radius + clearance + cfg.margin + l, Vector2::zeros());
    }
    for j in 0..env.n_agents() {
        if j == i || !env.active(j) {
            continue;
        }
        // The other vehicle's look-ahead point moves with its last command and its current.
        let sj = env.state(j);
        let (ej, nj) = unit(sj.heading());
        let cmd = env.last_action(j);
        let qj_dot = ej * cmd.v + nj * (l * cmd.w) + env.measured_current(j);
        circle(sj.position() + ej * l, clearance + cfg.margin + 2.0 * l, qj_dot);
    }
    // Vortex cores: h = (safe current - speed margin) - |V_c(q)| on the total field, whose
    // dangerous regions are crescents where vortices superpose; the gradient comes from central
    // differences. Rows only where the current is already strong.
    let field = env.current_field();
    let limit = cfgs.reward.safe_current - cfg.current_margin;
    let speed = field.speed(q);
    if speed > 0.5 * limit {
        let step = 0.25;
        let dx = Vector2::new(step, 0.0);
        let dy = Vector2::new(0.0, step);
        let g = Vector2::new(
            (field.speed(q + dx) - field.speed(q - dx)) / (2.0 * step),
            (field.speed(q + dy) - field.speed(q - dy)) / (2.0 * step),
        );
        let gn = g.norm();
        if gn > 1e-9 {
            let gh = g / gn;
            // h_dot = -g . (G u + V_c) >= -alpha h, divided by |g|.
            rows.push(Row { a: [gh.dot(&e), l * gh.dot(&n)], b: (alpha * (limit - speed) - g.dot(&drift)) / gn });
        }
    }
    // Walls: h = distance of q from the wall minus the inflated clearance.
    let [w, hgt] = cfgs.area;
    let rho = clearance + cfg.margin + l;
    let walls = [
        (q.x - rho, Vector2::new(1.0, 0.0)),
        (w - rho - q.x, Vector2::new(-1.0, 0.0)),
        (q.y - rho, Vector2::new(0.0, 1.0)),
        (hgt - rho - q.y, Vector2::new(0.0, -1.0)),
    ];
    for (h, inward) in walls {
        if h > cfg.range {
            continue;
        }
        // h_dot = inward . (G u + V_c) >= -alpha h.
        rows.push(Row { a: [-inward.dot(&e), -l * inward.dot(&n)], b: alpha * h + inward.dot(&drift) });
    }
}
