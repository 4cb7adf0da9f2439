//! A plain CSV layout for users' own multi-view, multi-sensor data.
//!
//! # Layout
//! One line per (sample, sensor), comma-separated:
//!
//! ```text
//! # lines starting with '#' and blank lines are ignored
//! class,view,sensor,f_1,f_2,...,f_d
//! ```
//!
//! An optional header line, recognised by the literal word `view` in its second field (e.g.
//! `class,view,sensor,f1,f2`), is skipped if it is the first non-comment line.
//!
//! * `class`: a class name (any text without a comma; surrounding spaces are trimmed). Classes are
//!   numbered in order of first appearance; at most [`Limits::max_classes`] (4096 by default).
//! * `view`: the view bin, a non-negative integer (`< n_views` when `n_views` is given, otherwise
//!   `n_views` is the largest view + 1), below [`Limits::max_views`] (1024 by default).
//! * `sensor`: a sensor name. The sensors, in order, are those of the first sample: the lines up to
//!   the first repetition of the first sensor's name. Every sensor keeps the feature count of its
//!   first line.
//! * `f_1..f_d`: finite numbers.
//!
//! A sample is a run of consecutive lines that list every sensor once, in the sensor order, with the
//! same class and view. [`write()`] produces this layout and [`parse`] reads it back exactly (numbers
//! are written with Rust's shortest round-trip formatting).

use std::path::Path;

use crate::dataset::{Dataset, Sample, Sensor};
use crate::error::{Error, Result};
use crate::limits::{Limits, read_file};

struct Record<'a> {
    line: usize,
    class: &'a str,
    view: usize,
    sensor: &'a str,
    features: Vec<f64>,
}

/// Parses the CSV layout (module docs) with the caps of [`Limits::default`]; `file` names the
/// source in errors, `name` becomes the data set's name. See [`parse_with`].
///
/// # Errors
/// [`Error::Parse`] with the 1-based line for invalid UTF-8, fewer than four fields, a bad view or
/// number, an unknown or out-of-order sensor, a sample cut short, a class or view change inside a
/// sample, or a wrong feature count; [`Error::LimitExceeded`] naming the line and the field for a
/// view at or above [`Limits::max_views`] or a class beyond [`Limits::max_classes`] distinct ones,
/// for `n_views` above [`Limits::max_views`], and for more (class, view) cells than samples and
/// [`Limits::max_cells`]; [`Error::InvalidParameter`] if there is no data line; [`Error::OneClass`]
/// if every sample has the same class (there is nothing to recognise).
///
/// ```
/// let text = "a,0,cam,1,2\na,0,mic,0.5\nb,1,cam,3,4\nb,1,mic,-1\n";
/// let d = datasets::table::parse(text.as_bytes(), "demo.csv", None)?;
/// assert_eq!((d.n_classes(), d.n_views(), d.n_sensors(), d.len()), (2, 2, 2, 2));
/// assert_eq!(d.samples()[1].features[0], vec![3.0, 4.0]);
/// assert!(datasets::table::parse(b"a,0,cam,1\na,0,cam,x\n", "bad.csv", None).is_err());
/// # Ok::<(), datasets::Error>(())
/// ```
pub fn parse(bytes: &[u8], file: &str, n_views: Option<usize>) -> Result<Dataset> {
    parse_with(bytes, file, n_views, &Limits::default())
}

/// [`parse`] with the view and class caps of `limits`: the number of view bins (`n_views`, or
/// the largest view + 1) is at most `limits.max_views`, the number of distinct classes at most
/// `limits.max_classes`, and `n_classes x n_views` at most the number of samples or
/// `limits.max_cells`, so the (class, view) tables built on the data stay proportionate to the
/// file. A view value is a bin index (it places the sample on the view circle), so it is not
/// renumbered; classes are names, numbered densely in order of first appearance.
///
/// # Errors
/// As [`parse`].
///
/// ```
/// use datasets::{Error, Limits};
/// let err = datasets::table::parse_with(b"a,4000000000,cam,1\n", "v.csv", None, &Limits::default()).unwrap_err();
/// assert!(matches!(&err, Error::LimitExceeded { setting: "max_views", .. }));
/// assert!(err.to_string().contains("line 1, field `view`"), "{err}");
/// ```
pub fn parse_with(bytes: &[u8], file: &str, n_views: Option<usize>, limits: &Limits) -> Result<Dataset> {
    let text = std::str::from_utf8(bytes).map_err(|e| {
        let line = 1 + bytes[..e.valid_up_to()].iter().filter(|&&b| b == b'\n').count();
        Error::parse(file, line, "invalid UTF-8")
    })?;
    if let Some(nv) = n_views
        && nv > limits.max_views
    {
        return Err(Error::limit(file, format!("n_views = {nv} view bins"), limits.max_views as u64, "max_views"));
    }
    let mut records = records(text, file, n_views, limits).peekable();
    let first = records.next().ok_or_else(|| Error::param("file", format!("{file} has no data lines")))??;
    // The sensors: the first sample's lines, up to the first repetition of the first sensor.
    let mut sensors: Vec<Sensor> = vec![Sensor::new(first.sensor, first.features.len())];
    let mut chunk = vec![first];
    while let Some(r) = records.next_if(|r| r.as_ref().map_or(true, |r| r.sensor != sensors[0].name)) {
        let r = r?;
        if sensors.iter().any(|s| s.name == r.sensor) {
            return Err(Error::parse(file, r.line, format!("sensor `{}` repeated within the first sample", r.sensor)));
        }
        sensors.push(Sensor::new(r.sensor, r.features.len()));
        chunk.push(r);
    }
    let mut class_names: Vec<String> = Vec::new();
    let mut class_index: std::collections::HashMap<&str, usize> = std::collections::HashMap::new();
    let mut samples = Vec::new();
    let mut sample_lines = Vec::new();
    loop {
        if chunk.len() == sensors.len() {
            let sample = sample_of(&chunk, &sensors, file, samples.len(), &mut |name, line| {
                if let Some(&c) = class_index.get(name) {
                    return Ok(c);
                }
                if class_names.len() >= limits.max_classes {
                    return Err(Error::limit(
                        file,
                        format!(
                            "line {line}, field `class`: `{name}` is distinct class number {}",
                            class_names.len() + 1
                        ),
                        limits.max_classes as u64,
                        "max_classes",
                    ));
                }
                class_names.push(name.to_string());
                class_index.insert(name, class_names.len() - 1);
                Ok(class_names.len() - 1)
            })?;
            sample_lines.push(chunk[0].line);
            samples.push(sample);
            chunk.clear();
        }
        match records.next() {
            Some(r) => chunk.push(r?),
            None => break,
        }
    }
    if let (Some(head), Some(last)) = (chunk.first(), chunk.last()) {
        return Err(Error::parse(
            file,
            last.line,
            format!("sample starting at line {} lacks sensor `{}`", head.line, sensors[chunk.len()].name),
        ));
    }
    let widest = samples.iter().zip(&sample_lines).max_by_key(|(s, _)| s.view).map_or((0, 0), |(s, &l)| (s.view, l));
    let n_views = n_views.unwrap_or(widest.0 + 1);
    let cells = class_names.len().saturating_mul(n_views);
    if cells > samples.len().max(limits.max_cells) {
        return Err(Error::limit(
            file,
            format!(
                "{} classes x {n_views} view bins (largest view {} at line {}) span {cells} (class, view) cells for {} samples",
                class_names.len(),
                widest.0,
                widest.1,
                samples.len()
            ),
            limits.max_cells as u64,
            "max_cells",
        ));
    }
    if class_names.len() < 2 {
        return Err(Error::OneClass {
            part: file.to_string(),
            class_name: class_names[0].clone(),
            n_samples: samples.len(),
        });
    }
    Dataset::new(file, class_names, n_views, sensors, samples)
}

/// The data lines of `text` as records, checking each view against `n_views` and the cap.
fn records<'a>(
    text: &'a str,
    file: &'a str,
    n_views: Option<usize>,
    limits: &'a Limits,
) -> impl Iterator<Item = Result<Record<'a>>> + 'a {
    let mut seen_data = false;
    text.lines().enumerate().filter_map(move |(i, line)| {
        let line_no = i + 1;
        let line = line.trim_end_matches('\r');
        if line.trim().is_empty() || line.trim_start().starts_with('#') {
            return None;
        }
        let mut fields = line.split(',');
        let (Some(class), Some(view), Some(sensor)) = (fields.next(), fields.next(), fields.next()) else {
            return Some(Err(Error::parse(file, line_no, "expected class,view,sensor,features...")));
        };
        if !seen_data && view.trim() == "view" {
            seen_data = true;
            return None;
        }
        seen_data = true;
        Some(record(line_no, class, view, sensor, fields, file, n_views, limits))
    })
}

#[allow(clippy::too_many_arguments)]
fn record<'a>(
    line_no: usize,
    class: &'a str,
    view: &str,
    sensor: &'a str,
    fields: std::str::Split<'_, char>,
    file: &str,
    n_views: Option<usize>,
    limits: &Limits,
) -> Result<Record<'a>> {
    let view: usize = view
        .trim()
        .parse()
        .map_err(|_| Error::parse(file, line_no, format!("view `{}` is not a non-negative integer", view.trim())))?;
    if let Some(nv) = n_views
        && view >= nv
    {
        return Err(Error::parse(file, line_no, format!("view {view} out of range (n_views = {nv})")));
    }
    if view >= limits.max_views {
        return Err(Error::limit(
            file,
            format!("line {line_no}, field `view`: view {view} needs {} view bins", view as u128 + 1),
            limits.max_views as u64,
            "max_views",
        ));
    }
    let features = fields
        .enumerate()
        .map(|(j, f)| {
            let f = f.trim();
            match f.parse::<f64>() {
                Ok(v) if v.is_finite() => Ok(v),
                _ => Err(Error::parse(file, line_no, format!("feature {}: `{f}` is not a finite number", j + 1))),
            }
        })
        .collect::<Result<Vec<_>>>()?;
    if features.is_empty() {
        return Err(Error::parse(file, line_no, "no features"));
    }
    Ok(Record { line: line_no, class: class.trim(), view, sensor: sensor.trim(), features })
}

/// One sample from the records of its lines (one per sensor, in order); `class_of` numbers the
/// class names.
fn sample_of<'a>(
    chunk: &[Record<'a>],
    sensors: &[Sensor],
    file: &str,
    group: usize,
    class_of: &mut dyn FnMut(&'a str, usize) -> Result<usize>,
) -> Result<Sample> {
    let head = &chunk[0];
    let mut features = Vec::with_capacity(sensors.len());
    for (r, s) in chunk.iter().zip(sensors) {
        if r.sensor != s.name {
            return Err(Error::parse(file, r.line, format!("expected sensor `{}`, found `{}`", s.name, r.sensor)));
        }
        if r.class != head.class || r.view != head.view {
            return Err(Error::parse(
                file,
                r.line,
                format!("class/view change inside the sample starting at line {}", head.line),
            ));
        }
        if r.features.len() != s.dim {
            return Err(Error::parse(
                file,
                r.line,
                format!("sensor `{}` has {} features here, {} before", s.name, r.features.len(), s.dim),
            ));
        }
        features.push(r.features.clone());
    }
    let class = class_of(head.class, head.line)?;
    Ok(Sample { class, view: head.view, features, group })
}

/// Reads and parses a CSV file in this layout, with the caps of [`Limits::default`].
///
/// # Errors
/// [`Error::Io`] if the file cannot be read; [`Error::LimitExceeded`] for a file above
/// [`Limits::max_file_bytes`]; otherwise as [`parse`].
///
/// ```no_run
/// let d = datasets::table::load("my_views.csv", Some(8))?;
/// # Ok::<(), datasets::Error>(())
/// ```
pub fn load(path: impl AsRef<Path>, n_views: Option<usize>) -> Result<Dataset> {
    load_with(path, n_views, &Limits::default())
}

/// [`load`] with the caps of `limits` (file size, views, classes).
///
/// # Errors
/// As [`load`].
///
/// ```no_run
/// let limits = datasets::Limits { max_file_bytes: 8 << 30, ..Default::default() };
/// let d = datasets::table::load_with("huge_views.csv", None, &limits)?;
/// # Ok::<(), datasets::Error>(())
/// ```
pub fn load_with(path: impl AsRef<Path>, n_views: Option<usize>, limits: &Limits) -> Result<Dataset> {
    let path = path.as_ref();
    let bytes = read_file(path, limits)?;
    parse_with(&bytes, &path.display().to_string(), n_views, limits)
}

/// Writes a data set in this layout (one line per sample and sensor).
///
/// Class and sensor names containing a comma or a line break, or starting with `#`, cannot be
/// represented; they are written with those characters replaced by `_`.
///
/// ```
/// use rand::SeedableRng;
/// let d = datasets::synthetic::toy_1d(&datasets::synthetic::Toy1dParams::default().check()?, &mut rand::rngs::StdRng::seed_from_u64(0))?;
/// let text = datasets::table::write(&d);
/// let back = datasets::table::parse(text.as_bytes(), "toy.csv", Some(1))?;
/// assert_eq!(back.samples(), d.samples());
/// # Ok::<(), datasets::Error>(())
/// ```
pub fn write(data: &Dataset) -> String {
    let clean = |s: &str| {
        let s: String = s.chars().map(|c| if c == ',' || c == '\n' || c == '\r' { '_' } else { c }).collect();
        match s.strip_prefix('#') {
            Some(rest) => format!("_{rest}"),
            None => s,
        }
    };
    let classes: Vec<String> = data.class_names().iter().map(|c| clean(c)).collect();
    let sensors: Vec<String> = data.sensors().iter().map(|s| clean(&s.name)).collect();
    let mut out = String::new();
    for s in data.samples() {
        for (name, f) in sensors.iter().zip(&s.features) {
            out.push_str(&format!("{},{},{}", classes[s.class], s.view, name));
            for v in f {
                out.push_str(&format!(",{v:?}"));
            }
            out.push('\n');
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn errors_name_the_line() {
        let cases: [(&str, usize); 7] = [
            ("a,0,x,1\na,0,y,1\nb,0,x,1\n", 3),          // sample cut short (y missing) at EOF
            ("a,0,x,1\na,0,y,1\nb,0,y,1\nb,0,x,1\n", 3), // sensor order
            ("a,0,x,1\na,1,y,1\n", 2),                   // view change inside a sample
            ("a,0,x,1\na,0,x,1,2\n", 2),                 // feature count
            ("# c\n\na,-1,x,1\n", 3),                    // negative view
            ("a,0,x,inf\n", 1),                          // non-finite
            ("a,0\n", 1),                                // too few fields
        ];
        for (text, line) in cases {
            match parse(text.as_bytes(), "f.csv", None) {
                Err(Error::Parse { line: l, .. }) => assert_eq!(l, line, "{text:?}"),
                other => panic!("{text:?}: {other:?}"),
            }
        }
        assert!(matches!(parse(b"a,5,x,1\n", "f", Some(3)), Err(Error::Parse { line: 1, .. })));
        let d = parse(b"# comment\nclass,view,sensor,f1\na,1,x,2\nb,0,x,3\n", "f", None).unwrap();
        assert_eq!((d.len(), d.n_views()), (2, 2));
        // One class only: nothing to recognise.
        assert!(matches!(parse(b"a,0,x,1\na,1,x,2\n", "f", None), Err(Error::OneClass { n_samples: 2, .. })));
        // A second header-like line is data, and an error.
        assert!(matches!(
            parse(b"class,view,sensor,f1\nclass,view,sensor,f1\n", "f", None),
            Err(Error::Parse { line: 2, .. })
        ));
        assert!(matches!(parse(b"# only comments\n", "f", None), Err(Error::InvalidParameter { .. })));
    }
}
