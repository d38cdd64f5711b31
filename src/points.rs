//! Point lists as CSV files with the header `x,y` (units).

use std::io::{Read, Write};
use std::path::Path;

use crate::model::Point;

/// A points file that cannot be read: the file, the line when there is
/// one, and what is wrong.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{origin}{}: {reason}", line.map(|l| format!(":{l}")).unwrap_or_default())]
pub struct PointsError {
    /// The file (or stream) read.
    pub origin: String,
    /// The 1-based line at fault, when there is one.
    pub line: Option<usize>,
    /// What is wrong.
    pub reason: String,
}

/// Reads points from CSV text with header `x,y`; `origin` names the source in
/// errors.
pub fn read_points_from(reader: impl Read, origin: &str) -> Result<Vec<Point>, PointsError> {
    let err = |line: Option<usize>, reason: String| PointsError {
        origin: origin.to_string(),
        line,
        reason,
    };
    let mut rdr = csv::ReaderBuilder::new()
        .trim(csv::Trim::All)
        .from_reader(reader);
    let headers = rdr
        .headers()
        .map_err(|e| err(None, format!("cannot read the header: {e}")))?
        .clone();
    if headers.len() != 2 || &headers[0] != "x" || &headers[1] != "y" {
        return Err(err(
            None,
            format!(
                "the header must be `x,y` (got `{}`)",
                headers.iter().collect::<Vec<_>>().join(",")
            ),
        ));
    }
    let mut points = Vec::new();
    for (i, rec) in rdr.records().enumerate() {
        let line = Some(i + 2);
        let rec = rec.map_err(|e| err(line, e.to_string()))?;
        if rec.len() != 2 {
            return Err(err(
                line,
                format!("expected 2 fields x,y (got {})", rec.len()),
            ));
        }
        let parse = |s: &str, name: &str| -> Result<f64, PointsError> {
            let v: f64 = s
                .parse()
                .map_err(|_| err(line, format!("{name} is not a number (`{s}`)")))?;
            if !v.is_finite() {
                return Err(err(line, format!("{name} must be finite (got {v})")));
            }
            Ok(v)
        };
        points.push(Point::new(parse(&rec[0], "x")?, parse(&rec[1], "y")?));
    }
    Ok(points)
}

/// Reads a points CSV file.
pub fn read_points(path: &Path) -> Result<Vec<Point>, PointsError> {
    let origin = path.display().to_string();
    let bytes =
        crate::files::read_limited(path, crate::files::MAX_TEXT).map_err(|reason| PointsError {
            origin: origin.clone(),
            line: None,
            reason: reason.0.replacen("cannot read", "cannot open", 1),
        })?;
    read_points_from(&bytes[..], &origin)
}

/// Writes points as CSV with header `x,y`, shortest round-trip decimals.
pub fn write_points(mut out: impl Write, points: &[Point]) -> std::io::Result<()> {
    writeln!(out, "x,y")?;
    for p in points {
        writeln!(out, "{},{}", p.x, p.y)?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_trip() {
        let pts = vec![Point::new(1.5, 2.0), Point::new(0.1 + 0.2, 9.999)];
        let mut buf = Vec::new();
        write_points(&mut buf, &pts).unwrap();
        assert_eq!(read_points_from(&buf[..], "mem").unwrap(), pts);
    }

    #[test]
    fn errors_name_the_line() {
        let e = read_points_from("x,y\n1,2\n3,abc\n".as_bytes(), "f.csv").unwrap_err();
        assert_eq!(e.to_string(), "f.csv:3: y is not a number (`abc`)");
        let e = read_points_from("a,b\n".as_bytes(), "f.csv").unwrap_err();
        assert!(e.to_string().starts_with("f.csv: the header must be"));
        let e = read_points_from("x,y\n1,NaN\n".as_bytes(), "f.csv").unwrap_err();
        assert_eq!(e.to_string(), "f.csv:2: y must be finite (got NaN)");
    }
}
