//! Priors from data: a raster of certainty (`map.prior = { file = ... }`)
//! or of target probability (`map.targets = { file = ... }`), read from
//! `.npy` (a 2-D little-endian float64 or float32 array, C order), `.csv`
//! (rows of comma-separated numbers) or `.tif` (a one-band TIFF or GeoTIFF,
//! by the `tiff` crate; its geographic tags are not read), and resampled
//! onto the search grid.
//!
//! Row 0 of the raster is its southern edge (the smallest y), column 0 its
//! western one, as coop's grid: `raster[r][c]` covers x in [ox + c s, ox +
//! (c + 1) s) and y in [oy + r s, oy + (r + 1) s) for a cell size s and an
//! origin (ox, oy), the raster's south-west corner in region units.
//!
//! **Resampling is area-weighted**: a grid cell's value is the mean of the
//! raster over the cell, each raster cell weighted by the area it shares
//! with it, and the part of the grid cell the raster does not cover counts
//! as `fill` (the map's `initial_certainty`, or no target probability).
//! Where the grids align (the same cell size, the origin on a cell corner)
//! each grid cell is exactly one raster value. The weights are separable
//! (an overlap along x times one along y), so a resample costs O(cells x
//! overlaps per cell) and no more.

/// A 2-D raster of finite values, row 0 the southern edge.
#[derive(Clone, Debug, PartialEq)]
pub struct Raster {
    /// Rows (along y).
    pub rows: usize,
    /// Columns (along x).
    pub cols: usize,
    /// Values, row-major, row 0 first.
    pub values: Vec<f64>,
}

/// Rasters over this many cells are refused (2^26: 512 MiB as float64).
pub const MAX_RASTER_CELLS: usize = 1 << 26;

impl Raster {
    /// The raster in `bytes`, in the format `name`'s extension says
    /// (`.npy` or `.csv`); the message says what is wrong.
    pub fn parse(bytes: &[u8], name: &str) -> Result<Raster, String> {
        let lower = name.to_ascii_lowercase();
        let r = if lower.ends_with(".npy") {
            parse_npy(bytes)?
        } else if lower.ends_with(".csv") {
            parse_csv(bytes)?
        } else if lower.ends_with(".tif") || lower.ends_with(".tiff") {
            parse_tiff(bytes)?
        } else {
            return Err("a raster is a .npy, .csv or .tif (GeoTIFF) file".into());
        };
        if r.rows == 0 || r.cols == 0 {
            return Err("the raster is empty".into());
        }
        if let Some(i) = r.values.iter().position(|v| !v.is_finite()) {
            return Err(format!(
                "the raster has a non-finite value ({}) at row {}, column {}",
                r.values[i],
                i / r.cols,
                i % r.cols
            ));
        }
        Ok(r)
    }

    /// The raster as a `.npy` file (float64, C order, row 0 first): what
    /// [`Raster::parse`] reads back, for scripts and tests that write data.
    pub fn to_npy(&self) -> Vec<u8> {
        let mut header = format!(
            "{{'descr': '<f8', 'fortran_order': False, 'shape': ({}, {}), }}",
            self.rows, self.cols
        );
        // The header is padded to a multiple of 64 bytes with the magic,
        // version and length, and ends in a newline.
        while (10 + header.len() + 1) % 64 != 0 {
            header.push(' ');
        }
        header.push('\n');
        let mut b = b"\x93NUMPY\x01\x00".to_vec();
        b.extend((header.len() as u16).to_le_bytes());
        b.extend(header.as_bytes());
        for x in &self.values {
            b.extend(x.to_le_bytes());
        }
        b
    }

    /// The raster's values resampled onto `cols` x `rows` cells of side
    /// `cell` from (0, 0), the raster's cells of side `size` from
    /// `origin`; the grid's area outside the raster counts as `fill`.
    pub fn resample(
        &self,
        (cols, rows, cell): (usize, usize, f64),
        size: f64,
        origin: [f64; 2],
        fill: f64,
    ) -> Vec<f64> {
        // For each grid column, the raster columns it overlaps and the
        // length of each overlap; the same for rows.
        let spans = |n: usize, m: usize, o: f64| -> Vec<Vec<(usize, f64)>> {
            (0..n)
                .map(|i| {
                    let (lo, hi) = (i as f64 * cell, (i + 1) as f64 * cell);
                    let first = ((lo - o) / size).floor().max(0.0) as usize;
                    let last = (((hi - o) / size).ceil().max(0.0) as usize).min(m);
                    (first..last)
                        .filter_map(|j| {
                            let a = (o + j as f64 * size).max(lo);
                            let b = (o + (j + 1) as f64 * size).min(hi);
                            (b > a).then_some((j, b - a))
                        })
                        .collect()
                })
                .collect()
        };
        let xs = spans(cols, self.cols, origin[0]);
        let ys = spans(rows, self.rows, origin[1]);
        let area = cell * cell;
        let mut out = Vec::with_capacity(cols * rows);
        for y in &ys {
            for x in &xs {
                // Aligned: one raster cell covers the grid cell whole, and
                // the cell is exactly its value.
                if let ([(r, wy)], [(c, wx)]) = (&y[..], &x[..]) {
                    if *wx == cell && *wy == cell {
                        out.push(self.values[r * self.cols + c]);
                        continue;
                    }
                }
                let (mut sum, mut covered) = (0.0, 0.0);
                for &(r, wy) in y {
                    let row = &self.values[r * self.cols..(r + 1) * self.cols];
                    for &(c, wx) in x {
                        sum += wx * wy * row[c];
                        covered += wx * wy;
                    }
                }
                out.push((sum + (area - covered).max(0.0) * fill) / area);
            }
        }
        out
    }
}

fn parse_npy(b: &[u8]) -> Result<Raster, String> {
    if b.len() < 10 || &b[..6] != b"\x93NUMPY" {
        return Err("not a .npy file (no \\x93NUMPY magic)".into());
    }
    let (header_len, start): (usize, usize) = match b[6] {
        1 => (u16::from_le_bytes([b[8], b[9]]) as usize, 10),
        2 | 3 if b.len() >= 12 => (u32::from_le_bytes([b[8], b[9], b[10], b[11]]) as usize, 12),
        v => return Err(format!("unsupported .npy version {v}")),
    };
    let header = b
        .get(start..start.saturating_add(header_len))
        .ok_or("the .npy header is cut short")?;
    let header = std::str::from_utf8(header).map_err(|_| "the .npy header is not text")?;
    let field = |key: &str| -> Option<&str> {
        let at = header.find(&format!("'{key}'"))? + key.len() + 2;
        let rest = header[at..].trim_start().strip_prefix(':')?.trim_start();
        Some(rest)
    };
    let descr = field("descr").ok_or("the .npy header has no 'descr'")?;
    let width = if descr.starts_with("'<f8'") {
        8
    } else if descr.starts_with("'<f4'") {
        4
    } else {
        return Err(format!(
            "the .npy array holds {}, not little-endian float64 or float32 ('<f8', '<f4')",
            descr.split(',').next().unwrap_or(descr)
        ));
    };
    if field("fortran_order").is_some_and(|f| f.starts_with("True")) {
        return Err("the .npy array is in Fortran order; save it in C order".into());
    }
    let shape = field("shape").ok_or("the .npy header has no 'shape'")?;
    let inner = shape
        .strip_prefix('(')
        .and_then(|s| s.split(')').next())
        .ok_or("the .npy shape is not a tuple")?;
    let dims: Vec<usize> = inner
        .split(',')
        .map(str::trim)
        .filter(|s| !s.is_empty())
        .map(|s| {
            s.parse::<usize>()
                .map_err(|_| format!("bad .npy shape ({inner})"))
        })
        .collect::<Result<_, _>>()?;
    let [rows, cols] = dims[..] else {
        return Err(format!(
            "the .npy array has {} dimensions (shape ({inner})), not 2",
            dims.len()
        ));
    };
    let n = rows
        .checked_mul(cols)
        .filter(|&n| n <= MAX_RASTER_CELLS)
        .ok_or_else(|| {
            format!("the raster of {rows} x {cols} cells is over the limit of {MAX_RASTER_CELLS}")
        })?;
    let data = &b[start + header_len..];
    if data.len() != n * width {
        return Err(format!(
            "the .npy data is {} bytes, not the {} its shape ({rows}, {cols}) needs",
            data.len(),
            n * width
        ));
    }
    let values = if width == 8 {
        data.chunks_exact(8)
            .map(|c| f64::from_le_bytes(c.try_into().expect("8 bytes")))
            .collect()
    } else {
        data.chunks_exact(4)
            .map(|c| f64::from(f32::from_le_bytes(c.try_into().expect("4 bytes"))))
            .collect()
    };
    Ok(Raster { rows, cols, values })
}

/// A one-band TIFF (a GeoTIFF's values; its geographic tags are not read:
/// `cell_size` and `origin` place it). TIFF rows run from the top, the
/// north: they are turned so that row 0 is the south, as coop's grid.
fn parse_tiff(b: &[u8]) -> Result<Raster, String> {
    use tiff::decoder::{Decoder, DecodingResult};
    let bad = |e: tiff::TiffError| format!("not a readable TIFF: {e}");
    let mut d = Decoder::new(std::io::Cursor::new(b)).map_err(bad)?;
    let (w, h) = d.dimensions().map_err(bad)?;
    match d.colortype().map_err(bad)? {
        tiff::ColorType::Gray(_) => {}
        other => {
            return Err(format!(
                "the TIFF holds {other:?} pixels, not one band of values"
            ))
        }
    }
    let (cols, rows) = (w as usize, h as usize);
    if rows.saturating_mul(cols) > MAX_RASTER_CELLS {
        return Err(format!(
            "the raster of {rows} x {cols} cells is over the limit of {MAX_RASTER_CELLS}"
        ));
    }
    let top_first: Vec<f64> = match d.read_image().map_err(bad)? {
        DecodingResult::F32(v) => v.into_iter().map(f64::from).collect(),
        DecodingResult::F64(v) => v,
        DecodingResult::U8(v) => v.into_iter().map(f64::from).collect(),
        DecodingResult::U16(v) => v.into_iter().map(f64::from).collect(),
        DecodingResult::U32(v) => v.into_iter().map(f64::from).collect(),
        DecodingResult::I8(v) => v.into_iter().map(f64::from).collect(),
        DecodingResult::I16(v) => v.into_iter().map(f64::from).collect(),
        DecodingResult::I32(v) => v.into_iter().map(f64::from).collect(),
        _ => return Err("the TIFF's samples are not 8- to 32-bit integers or floats".into()),
    };
    if top_first.len() != rows * cols {
        return Err(format!(
            "the TIFF has {} values for {rows} x {cols} pixels",
            top_first.len()
        ));
    }
    let values = top_first
        .chunks_exact(cols.max(1))
        .rev()
        .flatten()
        .copied()
        .collect();
    Ok(Raster { rows, cols, values })
}

fn parse_csv(b: &[u8]) -> Result<Raster, String> {
    let text = std::str::from_utf8(b).map_err(|_| "the .csv file is not UTF-8 text")?;
    let mut values = Vec::new();
    let (mut rows, mut cols) = (0, 0);
    for (i, line) in text.lines().enumerate() {
        let line = line.trim();
        if line.is_empty() || line.starts_with('#') {
            continue;
        }
        let row: Vec<f64> = line
            .split(',')
            .map(|x| {
                x.trim()
                    .parse::<f64>()
                    .map_err(|_| format!("line {}: `{}` is not a number", i + 1, x.trim()))
            })
            .collect::<Result<_, _>>()?;
        if rows == 0 {
            cols = row.len();
        } else if row.len() != cols {
            return Err(format!(
                "line {}: {} values, where the first row has {cols}",
                i + 1,
                row.len()
            ));
        }
        rows += 1;
        if rows * cols > MAX_RASTER_CELLS {
            return Err(format!(
                "the raster is over the limit of {MAX_RASTER_CELLS} cells"
            ));
        }
        values.extend(row);
    }
    Ok(Raster { rows, cols, values })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn npy(rows: usize, cols: usize, v: &[f64]) -> Vec<u8> {
        Raster {
            rows,
            cols,
            values: v.to_vec(),
        }
        .to_npy()
    }

    #[test]
    fn npy_and_csv_read_the_same_raster() {
        let v = [0.0, 0.25, 0.5, 0.75, 1.0, 0.125];
        let a = Raster::parse(&npy(2, 3, &v), "p.npy").unwrap();
        let b = Raster::parse(b"0, 0.25, 0.5\n# a comment\n0.75,1,0.125\n", "p.CSV").unwrap();
        assert_eq!(a, b);
        assert_eq!((a.rows, a.cols), (2, 3));
        for (bytes, name, says) in [
            (b"1,2\n3\n".to_vec(), "x.csv", "line 2: 1 values"),
            (b"1,x\n".to_vec(), "x.csv", "`x` is not a number"),
            (b"1,nan\n".to_vec(), "x.csv", "non-finite"),
            (b"".to_vec(), "x.csv", "empty"),
            (npy(2, 3, &v[..5]), "x.npy", "not the 48"),
            (b"PK\x03\x04 not npy".to_vec(), "x.npy", "magic"),
            (b"1\n".to_vec(), "x.png", ".npy, .csv or .tif"),
            (b"II*\0 cut".to_vec(), "x.tif", "not a readable TIFF"),
        ] {
            let e = Raster::parse(&bytes, name).unwrap_err();
            assert!(e.contains(says), "{name}: {e}");
        }
        // A float TIFF, north row first: the same raster, turned.
        let mut tif = std::io::Cursor::new(Vec::new());
        let north_first: Vec<f32> = v[3..].iter().chain(&v[..3]).map(|&x| x as f32).collect();
        tiff::encoder::TiffEncoder::new(&mut tif)
            .unwrap()
            .write_image::<tiff::encoder::colortype::Gray32Float>(3, 2, &north_first)
            .unwrap();
        assert_eq!(Raster::parse(tif.get_ref(), "p.tif").unwrap(), a);
        let mut three = npy(2, 3, &v);
        let at = three.windows(6).position(|w| w == b"(2, 3)").unwrap();
        three.splice(at..at + 6, b"(6,)  ".iter().copied());
        assert!(Raster::parse(&three, "x.npy")
            .unwrap_err()
            .contains("1 dimensions"));
    }

    #[test]
    fn aligned_grids_resample_exactly() {
        let r = Raster {
            rows: 2,
            cols: 3,
            values: vec![0.1, 0.2, 0.3, 0.4, 0.5, 0.6],
        };
        // The same cells: the same values.
        assert_eq!(r.resample((3, 2, 1.0), 1.0, [0.0, 0.0], 0.9), r.values);
        // Shifted by one cell east: column 0 is outside (fill), the last
        // raster column falls off the grid.
        assert_eq!(
            r.resample((3, 2, 1.0), 1.0, [1.0, 0.0], 0.9),
            vec![0.9, 0.1, 0.2, 0.9, 0.4, 0.5]
        );
        // Cells of 2 on a grid of 1: each raster value over four cells.
        let big = r.resample((6, 4, 1.0), 2.0, [0.0, 0.0], 0.0);
        assert_eq!(big[0], 0.1);
        assert_eq!(big[1], 0.1);
        assert_eq!(big[6 + 2], 0.2);
        assert_eq!(big[2 * 6 + 5], 0.6);
    }

    #[test]
    fn a_misaligned_raster_is_weighted_by_area_as_computed_by_hand() {
        // Raster cells of 1 from (0.5, 0.25); a grid cell of 1 at (0, 0)-(1, 1)
        // overlaps raster (0, 0) over [0.5, 1] x [0.25, 1] = 0.375, the rest
        // (0.625) is fill.
        let r = Raster {
            rows: 2,
            cols: 2,
            values: vec![0.8, 0.4, 0.2, 0.6],
        };
        let g = r.resample((2, 2, 1.0), 1.0, [0.5, 0.25], 0.0);
        assert!((g[0] - 0.375 * 0.8).abs() < 1e-12, "{}", g[0]);
        // Grid (1, 0) = [1, 2] x [0, 1]: raster (0, 0) over [1, 1.5] x
        // [0.25, 1] = 0.375 at 0.8, raster (0, 1) over [1.5, 2] x [0.25, 1]
        // = 0.375 at 0.4, fill 0.25 at 0.
        assert!(
            (g[1] - (0.375 * 0.8 + 0.375 * 0.4)).abs() < 1e-12,
            "{}",
            g[1]
        );
        // Grid (1, 1) = [1, 2] x [1, 2]: the four raster cells, 0.25 of the
        // cell each where they meet at (1.5, 1.25): row 0 over y in [1,
        // 1.25], row 1 over [1.25, 2].
        let want = 0.5 * 0.25 * 0.8 + 0.5 * 0.25 * 0.4 + 0.5 * 0.75 * 0.2 + 0.5 * 0.75 * 0.6;
        assert!((g[3] - want).abs() < 1e-12, "{} vs {want}", g[3]);
        // Constant rasters stay constant where they cover the cell whole.
        let c = Raster {
            rows: 4,
            cols: 4,
            values: vec![0.3; 16],
        };
        let g = c.resample((3, 3, 1.0), 1.3, [0.0, 0.0], 0.3);
        assert!(g.iter().all(|v| (v - 0.3).abs() < 1e-12), "{g:?}");
    }
}
