//! Prints the steady state the Fossen model reaches for a grid of commands (docs/model.md).
use mmots_sim::dynamics::{Dynamics, DynamicsMode, VehicleParams, VehicleState};
use nalgebra::Vector2;
fn main() {
    let d = Dynamics::new(DynamicsMode::Fossen, &VehicleParams::default()).unwrap();
    for v in [0.5, 1.0, 2.0, 3.0] {
        for w in [0.1, 0.25, 0.5, 1.0, 1.5, 2.0] {
            let mut s = VehicleState::default();
            for _ in 0..240 {
                d.step(&mut s, v, w, Vector2::zeros(), 0.25);
            }
            println!("v={v} w={w}: u={:.3} v={:.3} r={:.3}", s.nu.x, s.nu.y, s.nu.z);
        }
    }
}
