//! The signals CSV's numbers: shortest round-trip digits or a fixed number
//! of significant digits, rounded as decimals; and where a table's rows go as
//! they are recorded ([`RowSink`]).

use std::fmt::Write as _;

/// Appends one number in the CSV's form: Rust's shortest round-trip digits,
/// so equal bits give equal text and the text reads back to the same bits;
/// plain decimals in 1e-5 ≤ |v| < 1e16, exponent form outside (a tiny value
/// printed as a plain decimal would be hundreds of zeros).
pub fn write_number(out: &mut String, v: f64) {
    let a = v.abs();
    if a != 0.0 && a.is_finite() && !(1e-5..1e16).contains(&a) {
        let _ = write!(out, "{v:e}");
    } else {
        let _ = write!(out, "{v}");
    }
}

/// Appends a row as a CSV line.
pub fn push_row_csv(out: &mut String, row: &[f64]) {
    for (j, v) in row.iter().enumerate() {
        if j > 0 {
            out.push(',');
        }
        write_number(out, *v);
    }
    out.push('\n');
}

/// How a signals CSV writes its numbers.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum CsvPrecision {
    /// Shortest round-trip digits (up to 17): the text reads back to the same
    /// bits, so two runs compare to the last bit.
    Exact,
    /// Each value rounded to this many significant digits (correctly, as a
    /// decimal), then written as [`write_number`] writes that value.
    Significant(u8),
}

impl CsvPrecision {
    /// The fewest and most significant digits [`CsvPrecision::Significant`] takes.
    pub const DIGITS: std::ops::RangeInclusive<u8> = 3..=17;
    /// The files' default: 15 significant digits (`f64::DIGITS`, C's
    /// `DBL_DIG`: a decimal of up to 15 digits survives the trip through a
    /// double, so none of them is noise of the binary form). A 3600 s working
    /// cycle: 173 MB instead of 187 MB exact (ARCHITECTURE.md, "Signals stream").
    pub const DEFAULT_DIGITS: u8 = f64::DIGITS as u8;
}

impl Default for CsvPrecision {
    fn default() -> Self {
        Self::Significant(Self::DEFAULT_DIGITS)
    }
}

/// Appends a row as a CSV line at `precision`; `scratch` is reused between calls.
pub(crate) fn push_row_csv_at(
    out: &mut String,
    row: &[f64],
    precision: CsvPrecision,
    scratch: &mut String,
) {
    let CsvPrecision::Significant(digits) = precision else {
        return push_row_csv(out, row);
    };
    for (j, v) in row.iter().enumerate() {
        if j > 0 {
            out.push(',');
        }
        write_rounded(out, *v, digits, scratch);
    }
    out.push('\n');
}

/// Appends `v` rounded to `digits` significant digits (correctly, as a
/// decimal), written as [`write_number`] writes the rounded value.
///
/// The fast way rounds the shortest round-trip digits of `v` as a decimal
/// string. That gives the correctly rounded result except when those digits
/// end in a 5 just past the cut (then the exact binary value decides): no
/// midpoint between two `digits`-digit decimals can lie strictly between `v`
/// and its shortest digits, or it would be a shorter (or closer) decimal
/// that reads back to `v`. And up to 15 digits (`f64::DIGITS`) the rounded
/// decimal is itself the shortest form of the double it reads back to. Ties
/// and 16–17 digits take [`write_rounded_exactly`].
fn write_rounded(out: &mut String, v: f64, digits: u8, scratch: &mut String) {
    if !v.is_finite() || v == 0.0 {
        return write_number(out, v);
    }
    scratch.clear();
    let _ = write!(scratch, "{:e}", v.abs());
    let (mantissa, exponent) = scratch.split_once('e').unwrap_or((scratch.as_str(), "0"));
    let exponent: i32 = exponent.parse().unwrap_or(0);
    let mut d = [0u8; 24];
    let mut n = 0;
    for c in mantissa.bytes().filter(u8::is_ascii_digit) {
        if n < d.len() {
            d[n] = c - b'0';
            n += 1;
        }
    }
    let keep = usize::from(digits);
    if n <= keep {
        // already short enough: its shortest digits, as `write_number` places them
        return write_decimal(out, v < 0.0, &d[..n], exponent);
    }
    if keep > f64::DIGITS as usize || (d[keep] == 5 && n == keep + 1) {
        return write_rounded_exactly(out, v, digits, scratch);
    }
    let mut exponent = exponent;
    if d[keep] >= 5 {
        // round up, carrying
        let mut i = keep;
        loop {
            if i == 0 {
                // 9…9 → 10…0
                d[0] = 1;
                d[1..keep].fill(0);
                exponent += 1;
                break;
            }
            i -= 1;
            if d[i] == 9 {
                d[i] = 0;
            } else {
                d[i] += 1;
                break;
            }
        }
    }
    let mut len = keep;
    while len > 1 && d[len - 1] == 0 {
        len -= 1;
    }
    write_decimal(out, v < 0.0, &d[..len], exponent);
}

/// The slow, exact way of [`write_rounded`]: the exact binary value rounded
/// by the formatter, read back, written shortest.
fn write_rounded_exactly(out: &mut String, v: f64, digits: u8, scratch: &mut String) {
    let decimals = usize::from(digits.max(1) - 1);
    scratch.clear();
    let _ = write!(scratch, "{v:.decimals$e}");
    write_number(out, scratch.parse().unwrap_or(v));
}

/// Writes `±d₀.d₁d₂… × 10^exponent` (digits without trailing zeros) as
/// [`write_number`] writes the double of that decimal: a plain decimal in
/// 1e-5 ≤ |v| < 1e16, the exponent form outside.
fn write_decimal(out: &mut String, negative: bool, d: &[u8], exponent: i32) {
    let digit = |x: u8| char::from(b'0' + x);
    if negative {
        out.push('-');
    }
    if (-5..16).contains(&exponent) {
        if exponent < 0 {
            out.push_str("0.");
            for _ in 0..(-exponent - 1) {
                out.push('0');
            }
            out.extend(d.iter().map(|&x| digit(x)));
        } else {
            let whole = exponent as usize + 1;
            for i in 0..whole {
                out.push(d.get(i).map_or('0', |&x| digit(x)));
            }
            if d.len() > whole {
                out.push('.');
                out.extend(d[whole..].iter().map(|&x| digit(x)));
            }
        }
    } else {
        out.push(digit(d[0]));
        if d.len() > 1 {
            out.push('.');
            out.extend(d[1..].iter().map(|&x| digit(x)));
        }
        let _ = write!(out, "e{exponent}");
    }
}

/// Where rows go as they are recorded: a CSV file written as the run goes.
pub trait RowSink: std::fmt::Debug {
    /// Takes one CSV line (with its newline): the header.
    fn write_line(&mut self, line: &str) -> anyhow::Result<()>;
    /// Takes one signal row: its CSV line (with its newline) and its values
    /// (a sink of values, such as a recording, reads `row`).
    fn write_row(&mut self, line: &str, row: &[f64]) -> anyhow::Result<()> {
        let _ = row;
        self.write_line(line)
    }
    /// Completes the output (flushed and in place under its final name).
    fn finish(self: Box<Self>) -> anyhow::Result<()>;
    /// Pushes what is buffered to the file (after the header: a target that
    /// cannot take data, such as `/dev/full`, fails at the start, not at the end).
    fn flush(&mut self) -> anyhow::Result<()> {
        Ok(())
    }
    /// How the lines' numbers are to be written.
    fn precision(&self) -> CsvPrecision {
        CsvPrecision::default()
    }
}

/// Several sinks fed the same rows (the CSV file and a recording): the
/// first error stops all; each is finished, the first error reported.
#[derive(Debug)]
pub struct Tee(pub Vec<Box<dyn RowSink + Send>>);

impl RowSink for Tee {
    fn write_line(&mut self, line: &str) -> anyhow::Result<()> {
        self.0.iter_mut().try_for_each(|s| s.write_line(line))
    }

    fn write_row(&mut self, line: &str, row: &[f64]) -> anyhow::Result<()> {
        self.0.iter_mut().try_for_each(|s| s.write_row(line, row))
    }

    fn finish(self: Box<Self>) -> anyhow::Result<()> {
        let mut first = Ok(());
        for s in self.0 {
            let r = s.finish();
            if first.is_ok() {
                first = r;
            }
        }
        first
    }

    fn flush(&mut self) -> anyhow::Result<()> {
        self.0.iter_mut().try_for_each(|s| s.flush())
    }

    fn precision(&self) -> CsvPrecision {
        self.0.first().map(|s| s.precision()).unwrap_or_default()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The fast rounding against the formatter's exact one, text for text.
    #[test]
    fn rounding_the_shortest_digits_equals_rounding_the_exact_value() {
        let mut values = vec![
            0.5,
            1.25,
            2.5,
            0.125,
            1.5e-7,
            9.5,
            99.5,
            0.000_015,
            1e-5,
            9.999_999e-6,
            1e16,
            9.999_999_999_999_998e15,
            1.0,
            123_456.5,
            0.1,
            1.0 / 3.0,
            2.0 / 3.0,
            5e-324,
            1e308,
            12_113_483.934_555_642,
            -0.000_044_630_839_928_964_194,
            0.1 + 0.2,
        ];
        // deterministic pseudo-random doubles over the whole range, and over
        // the signals' range (1e-9..1e8)
        let mut x: u64 = 0x9E37_79B9_7F4A_7C15;
        let mut next = || {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            x
        };
        for _ in 0..20_000 {
            let v = f64::from_bits(next());
            if v.is_finite() {
                values.push(v);
            }
            let u = (next() >> 11) as f64 / (1u64 << 53) as f64;
            values.push((u * 2.0 - 1.0) * 10f64.powf((next() % 17) as f64 - 9.0));
        }
        let (mut fast, mut exact, mut scratch) = (String::new(), String::new(), String::new());
        for &v in &values {
            for digits in CsvPrecision::DIGITS {
                fast.clear();
                exact.clear();
                write_rounded(&mut fast, v, digits, &mut scratch);
                write_rounded_exactly(&mut exact, v, digits, &mut scratch);
                assert_eq!(fast, exact, "{v:e} to {digits} digits");
            }
        }
    }
}
