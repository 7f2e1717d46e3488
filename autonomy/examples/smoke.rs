#![allow(clippy::unwrap_used, clippy::print_stdout, missing_docs)]
use autonomy::knowledge::mars_network;
use autonomy::mars::*;
use autonomy::plan::PlanRng;
use rand::{Rng, SeedableRng};
fn main() {
    let net = mars_network().unwrap();
    let model = MarsModel::new(&net).unwrap();
    let setting = MarsSetting::new(MarsConfig::default(), model).unwrap();
    for budget in [50u32, 100] {
        for kind in PolicyKind::ALL {
            let mut gains = vec![]; let mut recs = vec![]; let mut t = 0.0; let mut uv = 0;
            for m in 0..10u64 {
                let mut rng = PlanRng::seed_from_u64(m);
                let world = MarsWorld::generate(&setting.config, &setting.model, &mut rng);
                let start = GridPose { x: rng.random_range(0..32), y: rng.random_range(0..32), heading: rng.random_range(0..8) };
                let mut pol = MarsPolicy::new(kind, &setting, 1000 + m);
                let out = run_mission(&setting, &world, start, budget, &mut pol, 77 + m);
                gains.push(out.info_gain); recs.push(out.recognition); t += out.planning_time_s; uv += out.uv_actions;
            }
            let mg: f64 = gains.iter().sum::<f64>() / 10.0; let mr: f64 = recs.iter().sum::<f64>() / 10.0;
            println!("budget {budget} {:>6}: gain {mg:7.2} recog {mr:.4} uv/mission {:.1} plan {t:.3}s", kind.name(), uv as f64 / 10.0);
        }
    }
}
