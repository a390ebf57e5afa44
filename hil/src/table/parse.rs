//! The bits read back from a `q_table.rs` (for `verify` on a results dir), as
//! Rust source: layout and comments do not matter.

/// Parses the `Q_BITS` rows of a `q_table.rs`.
pub fn parse_rust_bits(source: &str) -> Result<Vec<Vec<i32>>, ParseError> {
    let file = syn::parse_file(source).map_err(ParseError::Syntax)?;
    let table = file
        .items
        .iter()
        .find_map(|item| match item {
            syn::Item::Const(c) if c.ident == "Q_BITS" => Some(&*c.expr),
            _ => None,
        })
        .ok_or(ParseError::NoBits)?;
    let syn::Expr::Array(rows) = table else { return Err(ParseError::NoBits) };
    rows.elems
        .iter()
        .map(|row| match row {
            syn::Expr::Array(cells) => cells.elems.iter().map(rust_i32).collect(),
            other => Err(rust_bit(other)),
        })
        .collect()
}

/// An `i32` literal of a `q_table.rs` cell (`7`, `-7`, `7i32`).
fn rust_i32(cell: &syn::Expr) -> Result<i32, ParseError> {
    let int = |e: &syn::Expr| match e {
        syn::Expr::Lit(syn::ExprLit { lit: syn::Lit::Int(i), .. }) => i.base10_parse::<i64>().ok(),
        _ => None,
    };
    let value = match cell {
        syn::Expr::Unary(syn::ExprUnary { op: syn::UnOp::Neg(_), expr, .. }) => int(expr).map(|v| -v),
        other => int(other),
    };
    value.and_then(|v| i32::try_from(v).ok()).ok_or_else(|| rust_bit(cell))
}

fn rust_bit(cell: &syn::Expr) -> ParseError {
    ParseError::Bit(quote::ToTokens::to_token_stream(cell).to_string())
}

/// A `q_table.rs` whose bits cannot be read, and why.
#[derive(Debug, thiserror::Error)]
pub enum ParseError {
    /// Not Rust source.
    #[error("q_table.rs: not Rust source")]
    Syntax(#[source] syn::Error),
    /// No `Q_BITS` table of rows.
    #[error("q_table.rs: no `pub const Q_BITS: [[i32; 32]; STATES] = [ .. ];`")]
    NoBits,
    /// A cell that is not an i32 literal (shown as written).
    #[error("q_table.rs: `{0}` is not an i32")]
    Bit(String),
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rust_bits_parse_back() {
        let src =
            "pub const Q_BITS: [[i32; 2]; STATES] = [\n    [1, -2], // ring 0\n    [3, 4], // none\n];\n";
        assert_eq!(parse_rust_bits(src).unwrap(), vec![vec![1, -2], vec![3, 4]]);
        // Any layout of the same Rust, with the extremes of i32.
        let src =
            "/// doc\npub const Q_BITS: [[i32; 2]; 2] = [[-2147483648, 2147483647i32], /* x */\n [0,\n 5]];";
        assert_eq!(parse_rust_bits(src).unwrap(), vec![vec![i32::MIN, i32::MAX], vec![0, 5]]);
        let syntax = parse_rust_bits("nothing").unwrap_err();
        assert!(matches!(syntax, ParseError::Syntax(_)));
        assert!(std::error::Error::source(&syntax).is_some(), "the parser's own error is kept");
        assert!(matches!(parse_rust_bits("pub const RINGS: u32 = 3;"), Err(ParseError::NoBits)));
        for (cell, shown) in [("2147483648", "2147483648"), ("1.5", "1.5"), ("x", "x"), ("--1", "- - 1")] {
            let src = format!("pub const Q_BITS: [[i32; 1]; 1] = [[{cell}]];");
            match parse_rust_bits(&src) {
                Err(ParseError::Bit(s)) => assert_eq!(s, shown),
                other => panic!("{cell}: {other:?}"),
            }
        }
    }
}
