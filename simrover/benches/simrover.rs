//! Simulated seconds per wall second while driving, frames rendered per second, and the cost
//! of laying out a lab.

#![allow(missing_docs, clippy::unwrap_used, clippy::expect_used)]

use control::{drive_to, DriveConfig};
use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use hal::{body_to_world, ArmCamera, Clock, OmniDrive, Pose2, Twist2, UvLamp};
use rand::SeedableRng;
use simrover::{MarsLab, SimConfig};

fn driving(c: &mut Criterion) {
    let mut group = c.benchmark_group("drive");
    // One simulated second per iteration: throughput "elements" are simulated seconds.
    group.throughput(Throughput::Elements(1));
    let mut lab = MarsLab::new(SimConfig::default(), 1).unwrap();
    let mut turn = 1.0;
    group.bench_function("open_loop_1s_sim", |b| {
        b.iter(|| {
            // Circle slowly so the rover stays in the open.
            lab.command(Twist2 {
                vx_mps: 0.1,
                vy_mps: 0.0,
                wz_radps: 0.5 * turn,
            })
            .unwrap();
            for _ in 0..20 {
                lab.wait(0.05).unwrap();
            }
            turn = -turn;
        })
    });
    let mut config = SimConfig::default();
    config.slip.enabled = true;
    let mut lab = MarsLab::new(config, 2).unwrap();
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(2);
    group.throughput(Throughput::Elements(1));
    group.bench_function("pid_forward_step", |b| {
        b.iter(|| {
            let start = lab.sample_free_pose(&mut rng, 0.8).unwrap();
            lab.teleport(start).unwrap();
            let (x, y) = body_to_world(start, 0.3, 0.0);
            drive_to(
                &mut lab,
                Pose2::new(x, y, start.theta_rad),
                &DriveConfig::default(),
            )
            .unwrap()
        })
    });
    group.finish();
}

fn rendering(c: &mut Criterion) {
    let mut group = c.benchmark_group("render");
    group.throughput(Throughput::Elements(1));
    let mut lab = MarsLab::new(SimConfig::default(), 3).unwrap();
    group.bench_function("capture_800x600", |b| b.iter(|| lab.capture().unwrap()));
    lab.set_uv(true).unwrap();
    group.bench_function("capture_800x600_uv", |b| b.iter(|| lab.capture().unwrap()));
    group.finish();
}

fn layout(c: &mut Criterion) {
    let mut group = c.benchmark_group("layout");
    group.sample_size(10);
    let mut seed = 0;
    group.bench_function("marslab_new", |b| {
        b.iter(|| {
            seed += 1;
            MarsLab::new(SimConfig::default(), seed).unwrap()
        })
    });
    group.finish();
}

criterion_group!(benches, driving, rendering, layout);
criterion_main!(benches);
