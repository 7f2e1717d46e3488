#![allow(clippy::unwrap_used, clippy::expect_used, clippy::needless_range_loop, clippy::print_stdout, missing_docs)]
#[path = "support/synth.rs"]
mod synth;
use perception::*;
use std::time::Instant;

#[test]
#[ignore]
fn timing() {
    opencv::core::set_num_threads(1).unwrap();
    let spec = synth::Spec::vga();
    let sc = synth::scene(&spec, 3);
    let f = Frame::new(0.0, 640, 480, PixelEncoding::Rgb8, sc.image.rgb.clone()).unwrap();
    let cam = camera_for(&f, spec.ground_sampling_m);
    let cfgs: Vec<serde_json::Value> = serde_json::from_str(&std::env::var("CFGS").unwrap()).unwrap();
    for c in cfgs {
        let cfg: PerceptionConfig = serde_json::from_value(c.clone()).unwrap();
        let seg = RockSegmenter::new(cfg, None).unwrap();
        let (mut a, mut b) = (f64::MAX, f64::MAX);
        for _ in 0..15 {
            let t = Instant::now(); seg.superpixels(&f).unwrap(); a = a.min(t.elapsed().as_secs_f64() * 1e3);
            let t = Instant::now(); seg.detect(&f, &cam).unwrap(); b = b.min(t.elapsed().as_secs_f64() * 1e3);
        }
        println!("{c}: superpixels {a:.1} ms, pipeline {b:.1} ms (min of 15)");
    }
}

#[test]
#[ignore]
fn opencv_ops() {
    use opencv::core::{Mat, Size, Scalar, CV_32F, CV_8U, CV_8UC3, Point, BORDER_REPLICATE, BORDER_DEFAULT};
    use opencv::imgproc;
    opencv::core::set_num_threads(1).unwrap();
    let f32m = Mat::new_rows_cols_with_default(480, 640, CV_32F, Scalar::all(1.0)).unwrap();
    let u8m = Mat::new_rows_cols_with_default(480, 640, CV_8U, Scalar::all(100.0)).unwrap();
    let c3 = Mat::new_rows_cols_with_default(480, 640, CV_8UC3, Scalar::all(100.0)).unwrap();
    let time = |name: &str, f: &mut dyn FnMut()| { let mut best = f64::MAX; for _ in 0..20 { let t = Instant::now(); f(); best = best.min(t.elapsed().as_secs_f64()*1e3); } println!("{name}: {best:.2} ms"); };
    let mut out = Mat::default();
    time("box5 f32", &mut || imgproc::blur(&f32m, &mut out, Size::new(5,5), Point::new(-1,-1), BORDER_REPLICATE).unwrap());
    time("box5 f32 default border", &mut || imgproc::blur(&f32m, &mut out, Size::new(5,5), Point::new(-1,-1), BORDER_DEFAULT).unwrap());
    time("gauss5 u8", &mut || imgproc::gaussian_blur(&u8m, &mut out, Size::new(5,5), 1.4, 1.4, BORDER_DEFAULT).unwrap());
    time("canny u8", &mut || imgproc::canny(&u8m, &mut out, 30.0, 60.0, 3, true).unwrap());
    time("lab", &mut || imgproc::cvt_color_def(&c3, &mut out, imgproc::COLOR_BGR2Lab).unwrap());
    time("gauss3 c3", &mut || imgproc::gaussian_blur(&c3, &mut out, Size::new(3,3), 0.0, 0.0, BORDER_DEFAULT).unwrap());
    time("rgb2bgr", &mut || imgproc::cvt_color_def(&c3, &mut out, imgproc::COLOR_RGB2BGR).unwrap());
    time("box13 u8", &mut || imgproc::blur(&u8m, &mut out, Size::new(13,13), Point::new(-1,-1), BORDER_DEFAULT).unwrap());
}

#[test]
#[ignore]
fn describe_time() {
    opencv::core::set_num_threads(1).unwrap();
    let spec = synth::Spec::vga();
    let sc = synth::scene(&spec, 3);
    let f = Frame::new(0.0, 640, 480, PixelEncoding::Rgb8, sc.image.rgb.clone()).unwrap();
    let cfg: PerceptionConfig = serde_json::from_str(r#"{"slic":{"backend":"rust","region_size_px":10,"iterations":3,"downscale":1}}"#).unwrap();
    let seg = RockSegmenter::new(cfg, None).unwrap();
    let sp = seg.superpixels(&f).unwrap();
    let bgr: Vec<u8> = f.data.chunks(3).flat_map(|p| [p[2], p[1], p[0]]).collect();
    let mut best = f64::MAX;
    for _ in 0..30 { let t = Instant::now(); let d = perception::dev::describe(&bgr, &sp, &cfg.classify, 1).unwrap(); best = best.min(t.elapsed().as_secs_f64()*1e3); std::hint::black_box(d); }
    println!("describe: {best:.2} ms ({} superpixels)", sp.count);
}
