//! S-expressions, as BDDL (PDDL) writes them: atoms and parenthesised lists, `;` comments
//! to the end of the line.

/// One expression: an atom or a list, with the line it starts on (1-based).
#[derive(Debug, Clone, PartialEq)]
pub enum Sexpr {
    /// A word: `ontop`, `?jar.n.01`, `:goal`.
    Atom(String, usize),
    /// `( … )`.
    List(Vec<Sexpr>, usize),
}

impl Sexpr {
    /// The atom's text, if an atom.
    pub fn atom(&self) -> Option<&str> {
        match self {
            Sexpr::Atom(a, _) => Some(a),
            Sexpr::List(..) => None,
        }
    }

    /// The list's items, if a list.
    pub fn list(&self) -> Option<&[Sexpr]> {
        match self {
            Sexpr::List(items, _) => Some(items),
            Sexpr::Atom(..) => None,
        }
    }

    /// The line it starts on.
    pub fn line(&self) -> usize {
        match self {
            Sexpr::Atom(_, l) | Sexpr::List(_, l) => *l,
        }
    }

    /// A list whose first item is the atom `head` (case-insensitive).
    pub fn is_form(&self, head: &str) -> bool {
        self.list()
            .and_then(|l| l.first())
            .and_then(Sexpr::atom)
            .is_some_and(|a| a.eq_ignore_ascii_case(head))
    }
}

/// Why text is not an s-expression: the line and what is wrong.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("line {line}: {reason}")]
pub struct SyntaxError {
    /// 1-based line.
    pub line: usize,
    /// What is wrong.
    pub reason: String,
}

/// The top-level expressions of `text`.
pub fn parse(text: &str) -> Result<Vec<Sexpr>, SyntaxError> {
    // Stack of open lists: (items, line it opened on).
    let mut stack: Vec<(Vec<Sexpr>, usize)> = vec![(Vec::new(), 1)];
    let mut line = 1;
    let mut chars = text.chars().peekable();
    while let Some(c) = chars.next() {
        match c {
            '\n' => line += 1,
            ';' => {
                while chars.peek().is_some_and(|c| *c != '\n') {
                    chars.next();
                }
            }
            '(' => stack.push((Vec::new(), line)),
            ')' => {
                if stack.len() == 1 {
                    return Err(SyntaxError {
                        line,
                        reason: "')' closes nothing".into(),
                    });
                }
                let (items, at) = stack.pop().unwrap_or_default();
                if let Some(top) = stack.last_mut() {
                    top.0.push(Sexpr::List(items, at));
                }
            }
            c if c.is_whitespace() => {}
            c => {
                let mut word = String::from(c);
                while let Some(&n) = chars.peek() {
                    if n.is_whitespace() || n == '(' || n == ')' || n == ';' {
                        break;
                    }
                    word.push(n);
                    chars.next();
                }
                if let Some(top) = stack.last_mut() {
                    top.0.push(Sexpr::Atom(word, line));
                }
            }
        }
    }
    if stack.len() > 1 {
        let open = stack.last().map_or(line, |s| s.1);
        return Err(SyntaxError {
            line: open,
            reason: "'(' never closed".into(),
        });
    }
    Ok(stack.pop().map(|s| s.0).unwrap_or_default())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lists_atoms_comments_and_lines() {
        let e = parse("(define ; a comment (\n  (ontop a.n.01_1 b.n.01_1))\nx").expect("parses");
        assert_eq!(e.len(), 2);
        assert!(e[0].is_form("DEFINE"));
        let inner = &e[0].list().expect("a list")[1];
        assert_eq!(inner.line(), 2);
        assert_eq!(inner.list().expect("a list")[1].atom(), Some("a.n.01_1"));
        assert_eq!(e[1], Sexpr::Atom("x".into(), 3));
    }

    #[test]
    fn unbalanced_parentheses_name_the_line() {
        let err = parse("(a\n(b c)\n").expect_err("open");
        assert_eq!((err.line, err.reason.as_str()), (1, "'(' never closed"));
        let err = parse("(a)\n)").expect_err("closes nothing");
        assert_eq!(err.line, 2);
    }
}
