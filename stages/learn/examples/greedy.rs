//! A pursuer that turns towards the bearing in its observation at full speed (a check that the
//! observation carries what a chase needs). `cargo run --release -p mmots-learn --example greedy`.
use mmots_sim::{Action, Env, Policy, ScenarioConfig};

fn main() {
    let mut cfg = ScenarioConfig::preset("simple", 1, 2).expect("preset");
    cfg.max_steps = 500;
    cfg.spawn.min_separation = 40.0;
    let mut env = Env::new(cfg).expect("env");
    let n = env.n_agents();
    let np = env.config().pursuers;
    let mut ev: Vec<Box<dyn Policy + Send>> =
        (np..n).map(|i| mmots_sim::BuiltinPolicy::Scripted.build(env.role(i), 0)).collect();
    for ep in 0..10u64 {
        env.reset_in_place(ep).unwrap();
        let mut tot = vec![0.0; n];
        let mut caps = vec![0u32; n];
        let mut acts = vec![Action::default(); n];
        while env.running() {
            for i in 0..n {
                if !env.active(i) {
                    continue;
                }
                if i < np {
                    let o = env.obs(i);
                    let l = env.limits(env.role(i));
                    let bearing = o[o.len() - 2] as f64 * std::f64::consts::PI;
                    acts[i] = Action::new(l.v_max, (2.0 * bearing).clamp(-l.w_max, l.w_max));
                } else {
                    acts[i] = ev[i - np].act(&env, i);
                }
            }
            env.step_in_place(&acts).unwrap();
            for i in 0..n {
                tot[i] += env.rewards()[i];
                caps[i] += env.infos()[i].captures;
            }
        }
        println!(
            "ep {ep} t {} reward {:?} captures {:?}",
            env.t(),
            tot.iter().map(|x| x.round()).collect::<Vec<_>>(),
            caps
        );
    }
}
