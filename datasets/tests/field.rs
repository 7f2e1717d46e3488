//! Field data sets: the manifest's errors name the file and line, the synthetic set is
//! deterministic and its terrain classes are separable by the image features.

#![allow(clippy::unwrap_used, clippy::expect_used)]

use datasets::{
    image_features, load_field_samples, read_manifest, write_synthetic_field_set,
    SyntheticFieldSpec,
};
use studies::mvp::{FieldModel, TerrainClassifier};

fn temp_dir(name: &str) -> std::path::PathBuf {
    let dir = std::env::temp_dir().join(format!("continuum-field-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

#[test]
fn the_synthetic_set_is_deterministic_and_its_classes_separable() {
    let (a, b) = (temp_dir("a"), temp_dir("b"));
    let spec = SyntheticFieldSpec::default();
    let sa = write_synthetic_field_set(&a, &spec, 7).unwrap();
    let sb = write_synthetic_field_set(&b, &spec, 7).unwrap();
    assert_eq!(sa, sb);
    assert_eq!(
        std::fs::read(a.join("manifest.csv")).unwrap(),
        std::fs::read(b.join("manifest.csv")).unwrap()
    );
    assert_eq!(
        std::fs::read(a.join("images/pair_042.png")).unwrap(),
        std::fs::read(b.join("images/pair_042.png")).unwrap()
    );
    assert_eq!(sa.labelled, 30);
    assert!(sa.per_terrain.iter().all(|&n| n >= 10), "{sa:?}");
    let samples = load_field_samples(&a).unwrap();
    assert_eq!(samples.len(), 100);
    // Leave-one-out on the labelled examples: each class is mostly recognised.
    let classifier = TerrainClassifier::train(&samples).unwrap();
    for class in 0..3 {
        let p = classifier.confusion[class * 3 + class];
        assert!(p >= 0.6, "class {class}: P(right label) = {p:.2}");
    }
    // The classes' true water, from truth.csv, lines up with the counts' clusters.
    let model = FieldModel::train(&samples).unwrap();
    let truth = std::fs::read_to_string(a.join("truth.csv")).unwrap();
    let water: Vec<u8> = truth
        .lines()
        .skip(1)
        .map(|l| l.rsplit(',').next().unwrap().parse().unwrap())
        .collect();
    let agree = model
        .cells
        .iter()
        .zip(&water)
        .filter(|(c, &w)| c.1 == w)
        .count();
    assert!(
        agree >= 85,
        "{agree} of 100 counts clustered into their water class"
    );
    for d in [a, b] {
        std::fs::remove_dir_all(d).unwrap();
    }
}

#[test]
fn features_are_robust_to_a_saturated_patch() {
    let dir = temp_dir("glint");
    let mut img = image::RgbImage::from_pixel(40, 40, image::Rgb([100, 100, 100]));
    let plain = dir.join("plain.png");
    img.save(&plain).unwrap();
    for x in 0..8 {
        for y in 0..8 {
            img.put_pixel(x, y, image::Rgb([255, 255, 255]));
        }
    }
    let glint = dir.join("glint.png");
    img.save(&glint).unwrap();
    let (p, g) = (
        image_features(&plain).unwrap(),
        image_features(&glint).unwrap(),
    );
    assert!((p[0] - 100.0 / 255.0).abs() < 1e-9);
    assert_eq!(p, g, "a 4% saturated patch moved the median or the IQR");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn manifest_problems_name_the_file_and_the_line() {
    let dir = temp_dir("bad");
    let spec = SyntheticFieldSpec {
        pairs: 6,
        labelled_per_class: 2,
        ..SyntheticFieldSpec::default()
    };
    write_synthetic_field_set(&dir, &spec, 1).unwrap();
    let manifest = dir.join("manifest.csv");
    let good = std::fs::read_to_string(&manifest).unwrap();
    assert_eq!(read_manifest(&dir).unwrap().len(), 6);
    let cases = [
        ("image,count\nimages/pair_000.png,3\n", "nss_count", None),
        (
            "image,nss_count,terrain\nimages/pair_000.png,3,\nimages/pair_001.png,lots,\n",
            "lots",
            Some(":3"),
        ),
        (
            "image,nss_count,terrain\nimages/pair_000.png,3,swamp\n",
            "swamp",
            Some(":2"),
        ),
        ("image,nss_count,terrain\n", "no pairs", None),
        (
            "image,nss_count,terrain\nimages/absent.png,3,\n",
            "absent.png",
            None,
        ),
    ];
    for (text, needle, line) in cases {
        std::fs::write(&manifest, text).unwrap();
        let err = load_field_samples(&dir).unwrap_err().to_string();
        assert!(err.contains(needle), "{err}");
        if let Some(line) = line {
            assert!(err.contains(&format!("manifest.csv{line}")), "{err}");
        }
    }
    std::fs::write(&manifest, good).unwrap();
    std::fs::write(dir.join("images/pair_003.png"), b"garbage").unwrap();
    let err = load_field_samples(&dir).unwrap_err().to_string();
    assert!(err.contains("pair_003.png"), "{err}");
    std::fs::remove_dir_all(&dir).unwrap();
}
