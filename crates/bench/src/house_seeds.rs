//! Which generated houses a benchmark runs (the CLI's `--house-seeds`): a range `A..B` (both
//! ends included; `A..=B` is the same) or a comma list `3,7,42`.

/// The seeds `text` names, in order, without repeats.
pub fn parse(text: &str) -> Result<Vec<u64>, String> {
    let text = text.trim();
    let number = |s: &str| -> Result<u64, String> {
        s.trim().parse::<u64>().map_err(|_| {
            format!("{s:?} is not a house seed (a whole number ≥ 0); use A..B or a comma list")
        })
    };
    let seeds: Vec<u64> = if let Some((a, b)) = text.split_once("..") {
        let b = b.strip_prefix('=').unwrap_or(b);
        let (a, b) = (number(a)?, number(b)?);
        if a > b {
            return Err(format!("{text:?}: the range is empty ({a} > {b})"));
        }
        (a..=b).collect()
    } else {
        text.split(',').map(number).collect::<Result<_, _>>()?
    };
    let mut out = Vec::with_capacity(seeds.len());
    for s in seeds {
        if out.contains(&s) {
            return Err(format!("{text:?}: seed {s} is given twice"));
        }
        out.push(s);
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::parse;

    #[test]
    fn ranges_and_lists_parse_and_bad_ones_say_why() {
        assert_eq!(parse("11..14"), Ok(vec![11, 12, 13, 14]));
        assert_eq!(parse("1001..=1003"), Ok(vec![1001, 1002, 1003]));
        assert_eq!(parse("5..5"), Ok(vec![5]));
        assert_eq!(parse("3,7,42"), Ok(vec![3, 7, 42]));
        assert_eq!(parse(" 9 "), Ok(vec![9]));
        assert_eq!(parse("3, 7"), Ok(vec![3, 7]));
        let err = |s: &str| parse(s).expect_err(s);
        assert!(err("20..11").contains("empty"), "{}", err("20..11"));
        assert!(
            err("3,x").contains("\"x\" is not a house seed"),
            "{}",
            err("3,x")
        );
        assert!(err("1..").contains("not a house seed"));
        assert!(err("").contains("not a house seed"));
        assert!(err("-1,2").contains("not a house seed"));
        assert!(err("3,7,3").contains("seed 3 is given twice"));
    }
}
