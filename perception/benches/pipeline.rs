//! The perception pipeline per 640 x 480 frame, whole and the superpixel stage alone, for every
//! superpixel backend shipped. OpenCV is held to one thread so that the figures are per core.

#![allow(clippy::unwrap_used, clippy::expect_used, missing_docs)]

#[path = "../tests/support/synth.rs"]
mod synth;

use criterion::{criterion_group, criterion_main, Criterion};
use perception::{
    camera_for, Frame, PerceptionConfig, PixelEncoding, RockSegmenter, SlicAlgorithm, SlicConfig,
    SuperpixelBackend,
};

fn frame(image: &synth::Image) -> Frame {
    Frame::new(
        0.0,
        image.width as u32,
        image.height as u32,
        PixelEncoding::Rgb8,
        image.rgb.clone(),
    )
    .unwrap()
}

/// The configurations measured: the reference and the variants that trade time for quality.
fn configs() -> Vec<(&'static str, SlicConfig)> {
    let opencv = |region, iterations, downscale| SlicConfig {
        backend: SuperpixelBackend::OpenCv,
        algorithm: SlicAlgorithm::Slico,
        region_size_px: region,
        ruler: 10.0,
        iterations,
        downscale,
    };
    let rust = |region, iterations, downscale| SlicConfig {
        backend: SuperpixelBackend::Rust,
        ..opencv(region, iterations, downscale)
    };
    vec![
        ("opencv_slico_full_10it", SlicConfig::reference()),
        ("opencv_slico_full_3it", opencv(16, 3, 1)),
        ("opencv_slico_half_3it", opencv(8, 3, 2)),
        ("rust_slico_full_10it", rust(16, 10, 1)),
        ("rust_slico_full_5it", rust(16, 5, 1)),
        ("rust_slico_half_5it", rust(8, 5, 2)),
        ("default", SlicConfig::default()),
    ]
}

fn bench(c: &mut Criterion) {
    opencv::core::set_num_threads(1).unwrap();
    let spec = synth::Spec::vga();
    let scene = synth::scene(&spec, 3);
    let f = frame(&scene.image);
    let camera = camera_for(&f, spec.ground_sampling_m);
    let mut group = c.benchmark_group("superpixels_640x480");
    group.sample_size(20);
    for (name, slic) in configs() {
        let config = PerceptionConfig {
            slic,
            ..PerceptionConfig::default()
        };
        let segmenter = RockSegmenter::new(config, None).unwrap();
        group.bench_function(name, |b| b.iter(|| segmenter.superpixels(&f).unwrap()));
    }
    group.finish();
    let mut group = c.benchmark_group("pipeline_640x480");
    group.sample_size(20);
    for (name, slic) in configs() {
        let config = PerceptionConfig {
            slic,
            ..PerceptionConfig::default()
        };
        let segmenter = RockSegmenter::new(config, None).unwrap();
        group.bench_function(name, |b| b.iter(|| segmenter.detect(&f, &camera).unwrap()));
    }
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
