//! Size caps of the readers, so that no input (a gzip bomb, a header declaring a huge image, a
//! CSV naming view 4000000000) can make a loader allocate more than its caller allows.

/// The caps every reader applies; each one is named in the [`crate::Error::LimitExceeded`] it
/// raises, so a user with a larger legitimate input knows which field to raise. The plain
/// functions ([`crate::table::load`], [`crate::coil::load_dir`], [`crate::mfeat::gunzip`], ...)
/// use [`Limits::default`]; their `*_with` forms take a `Limits`.
///
/// ```
/// use datasets::Limits;
/// let big = Limits { max_views: 8192, ..Limits::default() };
/// assert_eq!(big.max_classes, Limits::default().max_classes);
/// let err = datasets::table::parse_with(b"a,5000,cam,1\n", "v.csv", None, &Limits::default()).unwrap_err();
/// assert!(err.to_string().contains("Limits::max_views"));
/// assert!(datasets::table::parse_with(b"a,5000,cam,1\nb,5000,cam,2\n", "v.csv", None, &big).is_ok());
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Limits {
    /// Largest file a loader reads, in bytes (default 1 GiB).
    pub max_file_bytes: u64,
    /// Largest output of a decompressor, in bytes (default 256 MiB; the embedded mfeat files
    /// inflate to under 2 MB each).
    pub max_decompressed_bytes: u64,
    /// Largest image a PNG header may declare, in pixels (default [`crate::coil::MAX_PIXELS`]).
    pub max_pixels: u64,
    /// Longest WAV a header may declare, in samples over all channels (default
    /// [`crate::mfcc::MAX_WAV_SAMPLES`]).
    pub max_wav_samples: u64,
    /// Most view bins tabular data may use: a view value must be below it (default 1024).
    pub max_views: usize,
    /// Most distinct classes tabular data may hold (default 4096).
    pub max_classes: usize,
    /// Most (class, view) cells tabular data may span without a sample in each: `n_classes x
    /// n_views` must be at most the number of samples or this cap, whichever is larger (default
    /// 65536). Every cell beyond the sample count is necessarily empty, and the tables built on
    /// the data (cell counts, symbol histograms, models) grow with the cells.
    pub max_cells: usize,
}

impl Default for Limits {
    fn default() -> Self {
        Limits {
            max_file_bytes: 1 << 30,
            max_decompressed_bytes: 1 << 28,
            max_pixels: crate::coil::MAX_PIXELS,
            max_wav_samples: crate::mfcc::MAX_WAV_SAMPLES,
            max_views: 1024,
            max_classes: 4096,
            max_cells: 1 << 16,
        }
    }
}

/// Reads a whole file, refusing one larger than `limits.max_file_bytes` before reading it (and
/// reading at most one byte more, should it grow meanwhile).
pub(crate) fn read_file(path: &std::path::Path, limits: &Limits) -> crate::Result<Vec<u8>> {
    use std::io::Read;
    let io = crate::error::io(path);
    let file = std::fs::File::open(path).map_err(&io)?;
    let len = file.metadata().map_err(&io)?.len();
    let too_big = |len: String| {
        crate::Error::limit(
            &path.display().to_string(),
            format!("file size {len} bytes"),
            limits.max_file_bytes,
            "max_file_bytes",
        )
    };
    if len > limits.max_file_bytes {
        return Err(too_big(len.to_string()));
    }
    let mut bytes = Vec::with_capacity(usize::try_from(len).unwrap_or(0));
    file.take(limits.max_file_bytes.saturating_add(1)).read_to_end(&mut bytes).map_err(&io)?;
    if bytes.len() as u64 > limits.max_file_bytes {
        return Err(too_big(format!("more than {}", limits.max_file_bytes)));
    }
    Ok(bytes)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn read_file_refuses_files_above_the_cap() {
        let dir = std::env::temp_dir().join(format!("datasets-limits-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("ten.bin");
        std::fs::write(&path, [7u8; 10]).unwrap();
        let small = Limits { max_file_bytes: 9, ..Limits::default() };
        match read_file(&path, &small) {
            Err(crate::Error::LimitExceeded { setting: "max_file_bytes", limit: 9, what, .. }) => {
                assert!(what.contains("10 bytes"), "{what}");
            }
            other => panic!("{other:?}"),
        }
        assert_eq!(read_file(&path, &Limits { max_file_bytes: 10, ..small }).unwrap(), vec![7u8; 10]);
        assert!(matches!(read_file(&dir.join("missing"), &small), Err(crate::Error::Io { .. })));
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
