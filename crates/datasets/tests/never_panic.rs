//! Every parser returns a typed error (never panics) on arbitrary bytes, and on mutations
//! (truncation, overwritten bytes) of real or well-formed files, which get past the magic numbers.
//! 256 cases per test by default; `PROPTEST_CASES=20000` for a longer run.

use proptest::prelude::*;

fn png_bytes(w: u32, h: u32, color: png::ColorType, data: &[u8]) -> Vec<u8> {
    let mut out = Vec::new();
    let mut enc = png::Encoder::new(&mut out, w, h);
    enc.set_color(color);
    enc.write_header().unwrap().write_image_data(data).unwrap();
    out
}

fn wav_bytes() -> Vec<u8> {
    let spec =
        hound::WavSpec { channels: 2, sample_rate: 8000, bits_per_sample: 16, sample_format: hound::SampleFormat::Int };
    let mut cur = std::io::Cursor::new(Vec::new());
    {
        let mut w = hound::WavWriter::new(&mut cur, spec).unwrap();
        for i in 0..64i16 {
            w.write_sample(i * 300).unwrap();
        }
        w.finalize().unwrap();
    }
    cur.into_inner()
}

const MSTAR: &[u8] = include_bytes!("../data/mstar/BTR70_HB03787.004");

fn mutate(base: &[u8], cut: usize, edits: &[(usize, u8)]) -> Vec<u8> {
    let mut b = base[..cut.min(base.len())].to_vec();
    for &(i, v) in edits {
        if !b.is_empty() {
            let n = b.len();
            b[i % n] = v;
        }
    }
    b
}

fn run_all(bytes: &[u8]) {
    let _ = datasets::mfeat::parse_csv(bytes, "fuzz.csv", None);
    let _ = datasets::mfeat::parse_csv(bytes, "fuzz.csv", Some(3));
    let _ = datasets::table::parse(bytes, "fuzz.csv", None);
    let _ = datasets::table::parse(bytes, "fuzz.csv", Some(2));
    let _ = datasets::mstar::parse(bytes, "fuzz.000");
    let _ = datasets::coil::decode_png(bytes, "fuzz.png");
    let _ = datasets::mfcc::read_wav(bytes, "fuzz.wav");
    let _ = datasets::mfeat::gunzip(bytes, "fuzz.gz");
    // Tight caps: whatever parses stays within them.
    let tight =
        datasets::Limits { max_views: 3, max_classes: 2, max_pixels: 8, max_wav_samples: 16, ..Default::default() };
    if let Ok(d) = datasets::table::parse_with(bytes, "fuzz.csv", None, &tight) {
        assert!(d.n_views() <= 3 && d.n_classes() <= 2);
    }
    if let Ok(img) = datasets::coil::decode_png_with(bytes, "fuzz.png", &tight) {
        assert!(img.pixels.len() <= 8);
    }
    if let Ok(w) = datasets::mfcc::read_wav_with(bytes, "fuzz.wav", &tight) {
        assert!(w.samples.len() <= 16);
    }
    let _ = datasets::mfeat::gunzip_with(bytes, "fuzz.gz", &datasets::Limits { max_decompressed_bytes: 64, ..tight });
}

proptest! {
    #[test]
    fn arbitrary_bytes(bytes in prop::collection::vec(any::<u8>(), 0..512)) {
        run_all(&bytes);
    }

    #[test]
    fn csv_like_text(text in "[0-9a-z,.#\\-e\n ]{0,300}") {
        run_all(text.as_bytes());
    }

    /// Any view value (up to u64::MAX) and any number of classes: tabular data either load
    /// within the caps or fail with a typed error; never a dense table sized by a raw value.
    #[test]
    fn table_view_and_class_counts_stay_within_the_caps(
        rows in prop::collection::vec((0usize..40, any::<u64>(), 0u8..4), 1..40),
    ) {
        let text: String = rows.iter().map(|(c, v, k)| format!("c{c},{},cam,1\n", v >> (8 * *k))).collect();
        let limits = datasets::Limits { max_views: 64, max_classes: 8, ..Default::default() };
        match datasets::table::parse_with(text.as_bytes(), "t.csv", None, &limits) {
            Ok(d) => prop_assert!(d.n_views() <= 64 && d.n_classes() <= 8),
            Err(e) => prop_assert!(matches!(e, datasets::Error::LimitExceeded { .. } | datasets::Error::Parse { .. }), "{}", e),
        }
    }

    /// Mutated gzip streams inflate within the cap or fail with a typed error.
    #[test]
    fn mutated_gzip(cut in 0usize..2000, edits in prop::collection::vec((0usize..2000, any::<u8>()), 0..4)) {
        let gz = include_bytes!("hostile/bomb_1mib.gz");
        let b = mutate(gz, cut, &edits);
        let limits = datasets::Limits { max_decompressed_bytes: 1 << 16, ..Default::default() };
        if let Ok(out) = datasets::mfeat::gunzip_with(&b, "g.gz", &limits) {
            prop_assert!(out.len() <= 1 << 16);
        }
    }

    #[test]
    fn mutated_mstar_chip(cut in 0usize..140_000, edits in prop::collection::vec((0usize..2500, any::<u8>()), 0..4)) {
        let b = mutate(MSTAR, cut, &edits);
        if let Ok(chip) = datasets::mstar::parse(&b, "m") {
            // Whatever parses has consistent sizes.
            prop_assert_eq!(chip.magnitude.len(), chip.rows * chip.cols);
            prop_assert_eq!(chip.phase.len(), chip.rows * chip.cols);
            let _ = datasets::mstar::ChipFeatures::default().extract(&chip);
        }
    }

    #[test]
    fn mutated_png(cut in 0usize..200, edits in prop::collection::vec((0usize..200, any::<u8>()), 0..4), rgb in any::<bool>()) {
        let base = if rgb {
            png_bytes(4, 3, png::ColorType::Rgb, &[90u8; 36])
        } else {
            png_bytes(5, 2, png::ColorType::Grayscale, &[7u8; 10])
        };
        let b = mutate(&base, cut, &edits);
        if let Ok(img) = datasets::coil::decode_png(&b, "p") {
            prop_assert_eq!(img.pixels.len(), img.width * img.height);
            prop_assert!(img.pixels.iter().all(|p| (0.0..=1.0).contains(p)));
        }
    }

    #[test]
    fn mutated_wav(cut in 0usize..200, edits in prop::collection::vec((0usize..200, any::<u8>()), 0..4)) {
        let b = mutate(&wav_bytes(), cut, &edits);
        if let Ok(w) = datasets::mfcc::read_wav(&b, "w") {
            prop_assert!(w.samples.iter().all(|s| s.is_finite()));
            if !w.samples.is_empty() && w.sample_rate >= 100 {
                let m = datasets::mfcc::MfccParams::speech(f64::from(w.sample_rate)).check().unwrap();
                let _ = m.compute(&w.samples);
            }
        }
    }
}
