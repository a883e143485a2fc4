//! `--set KEY=VALUE`: command-line overrides of world fields, applied to
//! the world's RON text before it is parsed, so an override is parsed and
//! validated exactly like the file. `KEY` is a dotted path of field names
//! (`controller.gain`, `robots.seed`, `avoidance.margin`); `VALUE` is RON
//! (`2`, `true`, `"crazyflie"`, `Cbf(gamma: 2.0)`). A field the file does
//! not set is added. An error inside an override names the `--set`; any
//! other error points into the file at its original line and column.

use super::validate::Locate;
use crate::error::{locate_offset, skip_comment_or_string, InputError, Seg, SourceLocation};
use std::path::{Path, PathBuf};

/// One `--set KEY=VALUE`.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct SetArg {
    /// The field path, e.g. `controller.gain`.
    pub key: String,
    /// The RON value put there.
    pub value: String,
}

impl SetArg {
    /// As the user wrote it, `KEY=VALUE`.
    pub fn text(&self) -> String {
        format!("{}={}", self.key, self.value)
    }
}

impl std::str::FromStr for SetArg {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        let (key, value) = s
            .split_once('=')
            .ok_or_else(|| format!("--set wants KEY=VALUE (e.g. controller.gain=2), got {s:?}"))?;
        let key = key.trim();
        let ok_segment = |seg: &str| {
            !seg.is_empty()
                && seg.chars().all(|c| c.is_ascii_alphanumeric() || c == '_')
                && !seg.starts_with(|c: char| c.is_ascii_digit())
        };
        if !key.split('.').all(ok_segment) {
            return Err(format!(
                "--set {s}: KEY must be field names joined by dots (e.g. controller.gain), got {key:?}"
            ));
        }
        let value = value.trim();
        if value.is_empty() || value.contains(['\n', '\r']) {
            return Err(format!(
                "--set {s}: VALUE must be one line of RON (e.g. 2.0, true, \"crazyflie\")"
            ));
        }
        Ok(SetArg {
            key: key.to_string(),
            value: value.to_string(),
        })
    }
}

/// A replaced or inserted stretch of the edited text.
#[derive(Debug, Clone)]
struct Edit {
    /// Byte range in the edited text.
    start: usize,
    new_len: usize,
    /// Bytes of the original text it replaced.
    old_len: usize,
    /// The `--set` it came from.
    set: String,
}

/// A world's text with overrides applied, and the way back to the file.
#[derive(Debug, Clone)]
pub struct Overridden {
    /// The world file.
    pub path: PathBuf,
    /// Its text as read.
    pub original: String,
    /// The text with every override applied (what is parsed).
    pub edited: String,
    edits: Vec<Edit>,
}

impl Overridden {
    /// Applies `sets` in order to `source` (the text of `path`).
    pub fn apply(path: &Path, source: &str, sets: &[SetArg]) -> Result<Self, InputError> {
        let mut o = Overridden {
            path: path.to_path_buf(),
            original: source.to_string(),
            edited: source.to_string(),
            edits: Vec::new(),
        };
        for s in sets {
            o.apply_one(s)?;
        }
        Ok(o)
    }

    /// The `--set` arguments applied, as written (for `summary.json`).
    pub fn sets(&self) -> Vec<String> {
        let mut v: Vec<String> = self.edits.iter().map(|e| e.set.clone()).collect();
        v.dedup();
        v
    }

    fn apply_one(&mut self, s: &SetArg) -> Result<(), InputError> {
        let here = |msg: String, hint: &str| {
            InputError::new(msg)
                .at(set_location(&s.text(), 1))
                .hint(hint.to_string())
        };
        let segs: Vec<&str> = s.key.split('.').collect();
        let bytes = self.edited.as_bytes();
        let Some(mut open) = first_paren(bytes, 0, bytes.len()) else {
            return Err(here(
                format!("cannot set `{}`: {} holds no world `( … )`", s.key, self.path.display()),
                "check the world file",
            ));
        };
        for (i, seg) in segs.iter().enumerate() {
            let bytes = self.edited.as_bytes();
            let close = matching_close(bytes, open);
            match find_field(bytes, open + 1, close, seg) {
                Some((key, _, vend)) if i + 1 == segs.len() => {
                    // The key is rewritten too, so that an error located at
                    // the field (its key) lands in the override.
                    self.replace(key, vend, &format!("{seg}: {}", s.value), &s.text());
                    return Ok(());
                }
                Some((_, vstart, vend)) => match struct_paren(bytes, vstart, vend) {
                    Some(p) => open = p,
                    None => {
                        let prefix = segs[..=i].join(".");
                        return Err(here(
                            format!(
                                "cannot set `{}`: `{prefix}` is `{}` in {}, not a structure with fields",
                                s.key,
                                self.edited[vstart..vend].trim(),
                                self.path.display()
                            ),
                            &format!("set it whole, e.g. --set '{prefix}=…' with the value written as in the file"),
                        ));
                    }
                },
                None => {
                    // Not in the file: add it (nested as needed) at the
                    // start of the enclosing structure.
                    let mut text = s.value.clone();
                    for later in segs[i + 1..].iter().rev() {
                        text = format!("({later}: {text})");
                    }
                    let text = format!("{seg}: {text}, ");
                    self.replace(open + 1, open + 1, &text, &s.text());
                    return Ok(());
                }
            }
        }
        Ok(())
    }

    fn replace(&mut self, start: usize, end: usize, text: &str, set: &str) {
        let delta = text.len() as isize - (end - start) as isize;
        let mut old_len = end - start;
        let mut inside_earlier = false;
        let mut kept = Vec::with_capacity(self.edits.len() + 1);
        for e in self.edits.drain(..) {
            let e_end = e.start + e.new_len;
            if e.start >= end {
                // After the new stretch (an insertion at an edit's start goes before it).
                kept.push(Edit {
                    start: (e.start as isize + delta) as usize,
                    ..e
                });
            } else if e_end <= start && e.start < start {
                kept.push(e);
            } else if e.start <= start && end <= e_end {
                // The new stretch lies inside an earlier override's: that one grows.
                inside_earlier = true;
                kept.push(Edit {
                    new_len: (e.new_len as isize + delta) as usize,
                    ..e
                });
            } else {
                // An earlier override inside the replaced stretch: absorbed.
                old_len = old_len + e.old_len - e.new_len;
            }
        }
        self.edited.replace_range(start..end, text);
        if !inside_earlier {
            kept.push(Edit {
                start,
                new_len: text.len(),
                old_len,
                set: set.to_string(),
            });
        }
        kept.sort_by_key(|e| e.start);
        self.edits = kept;
    }

    /// Where a byte offset of the edited text is: in a `--set`, or at its
    /// place in the original file.
    pub fn location_of(&self, offset: usize) -> SourceLocation {
        let mut shift: isize = 0;
        for e in &self.edits {
            if offset < e.start {
                break;
            }
            if offset < e.start + e.new_len {
                return set_location(&e.set, 1 + offset - e.start);
            }
            shift += e.new_len as isize - e.old_len as isize;
        }
        let orig = (offset as isize - shift).clamp(0, self.original.len() as isize) as usize;
        crate::error::offset_to_location(&self.path, &self.original, orig)
    }

    /// Moves a location in the edited text (a parse error's) to where it
    /// belongs.
    pub fn relocate(&self, e: InputError) -> InputError {
        let Some(loc) = &e.location else { return e };
        if loc.file != self.path {
            return e;
        }
        let offset = line_col_to_offset(&self.edited, loc.line, loc.col);
        InputError {
            location: Some(self.location_of(offset)),
            ..e
        }
    }
}

impl Locate for Overridden {
    fn file(&self) -> &Path {
        &self.path
    }

    fn locate(&self, field: &[&str]) -> SourceLocation {
        let segs: Vec<Seg> = field.iter().map(|k| Seg::Key(k)).collect();
        self.location_of(locate_offset(&self.edited, &segs))
    }
}

/// An error location that is a `--set` argument, not a file.
fn set_location(set: &str, _col: usize) -> SourceLocation {
    SourceLocation {
        file: PathBuf::from(format!("--set {set}")),
        line: 0,
        col: 0,
    }
}

fn line_col_to_offset(text: &str, line: usize, col: usize) -> usize {
    let start: usize = text
        .split_inclusive('\n')
        .take(line.saturating_sub(1))
        .map(str::len)
        .sum();
    let rest = &text[start.min(text.len())..];
    start
        + rest
            .char_indices()
            .nth(col.saturating_sub(1))
            .map_or(rest.len(), |(i, _)| i)
}

/// The first `(` in `from..to` outside comments and strings.
fn first_paren(bytes: &[u8], from: usize, to: usize) -> Option<usize> {
    let mut i = from;
    while i < to {
        if let Some(j) = skip_comment_or_string(bytes, i) {
            i = j;
            continue;
        }
        if bytes[i] == b'(' {
            return Some(i);
        }
        i += 1;
    }
    None
}

/// The `(` that opens the fields of a value `vstart..vend`: `( … )` or
/// `Variant( … )` (also `Some(( … ))`), if it is one.
fn struct_paren(bytes: &[u8], vstart: usize, vend: usize) -> Option<usize> {
    let mut i = vstart;
    while i < vend && is_ident(bytes[i]) {
        i += 1;
    }
    let ident = &bytes[vstart..i];
    let p = first_paren(bytes, i, vend)?;
    if bytes[i..p].iter().any(|b| !b.is_ascii_whitespace()) {
        return None;
    }
    if ident == b"Some" {
        if let Some(inner) = first_paren(bytes, p + 1, vend) {
            if bytes[p + 1..inner].iter().all(u8::is_ascii_whitespace) {
                return Some(inner);
            }
        }
    }
    Some(p)
}

/// The bracket that closes the one at `open`.
fn matching_close(bytes: &[u8], open: usize) -> usize {
    let mut depth = 0usize;
    let mut i = open;
    while i < bytes.len() {
        if let Some(j) = skip_comment_or_string(bytes, i) {
            i = j;
            continue;
        }
        match bytes[i] {
            b'(' | b'[' | b'{' => depth += 1,
            b')' | b']' | b'}' => {
                depth -= 1;
                if depth == 0 {
                    return i;
                }
            }
            _ => {}
        }
        i += 1;
    }
    bytes.len()
}

/// Field `name` directly inside `from..to` (depth 0): the offset of its
/// key, and its value's byte range from its first character to its last
/// (comments and the separating comma excluded).
fn find_field(bytes: &[u8], from: usize, to: usize, name: &str) -> Option<(usize, usize, usize)> {
    let mut i = from;
    let mut depth = 0usize;
    while i < to {
        if let Some(j) = skip_comment_or_string(bytes, i) {
            i = j;
            continue;
        }
        match bytes[i] {
            b'(' | b'[' | b'{' => depth += 1,
            b')' | b']' | b'}' => depth = depth.saturating_sub(1),
            _ if depth == 0 && (i == from || !is_ident(bytes[i - 1])) && bytes[i..to].starts_with(name.as_bytes()) => {
                let after = i + name.len();
                let mut k = after;
                while k < to && bytes[k].is_ascii_whitespace() {
                    k += 1;
                }
                if (after >= to || !is_ident(bytes[after])) && k < to && bytes[k] == b':' {
                    let (vstart, vend) = value_span(bytes, k + 1, to);
                    return Some((i, vstart, vend));
                }
            }
            _ => {}
        }
        i += 1;
    }
    None
}

/// A value starting after `from` (its `:`), ending before the comma or
/// bracket that ends it at depth 0.
fn value_span(bytes: &[u8], from: usize, to: usize) -> (usize, usize) {
    let mut i = from;
    // Skip whitespace and comments before the value.
    loop {
        while i < to && bytes[i].is_ascii_whitespace() {
            i += 1;
        }
        if i < to && bytes[i] == b'/' {
            if let Some(j) = skip_comment_or_string(bytes, i) {
                i = j;
                continue;
            }
        }
        break;
    }
    let start = i;
    let mut end = i;
    let mut depth = 0usize;
    while i < to {
        if let Some(j) = skip_comment_or_string(bytes, i) {
            if bytes[i] == b'"' {
                end = j;
            }
            i = j;
            continue;
        }
        match bytes[i] {
            b'(' | b'[' | b'{' => depth += 1,
            b')' | b']' | b'}' if depth == 0 => break,
            b')' | b']' | b'}' => depth -= 1,
            b',' if depth == 0 => break,
            _ => {}
        }
        if !bytes[i].is_ascii_whitespace() {
            end = i + 1;
        }
        i += 1;
    }
    (start, end.max(start))
}

fn is_ident(b: u8) -> bool {
    b.is_ascii_alphanumeric() || b == b'_'
}

#[cfg(test)]
mod tests {
    use super::*;

    const WORLD: &str = "// gain: 9\n(\n  name: \"w\", // robots: x\n  controller: (gain: 1.0, max_speed: None),\n  robots: Random(count: 6, seed: 1, center: (0.0, 0.0, 0.0), half_extent: (1.0, 1.0, 1.0)),\n  dynamics: Integrator,\n)\n";

    fn set(s: &str) -> SetArg {
        s.parse().unwrap()
    }

    #[test]
    fn replaces_nested_fields_and_adds_missing_ones() {
        let p = Path::new("w.ron");
        let o = Overridden::apply(
            p,
            WORLD,
            &[
                set("controller.gain=2"),
                set("robots.seed=4"),
                set("sensing.noise_std=0.01"),
                set("duration=3"),
            ],
        )
        .unwrap();
        assert!(
            o.edited.contains("controller: (gain: 2, max_speed: None)"),
            "{}",
            o.edited
        );
        assert!(o.edited.contains("Random(count: 6, seed: 4, center"), "{}", o.edited);
        assert!(
            o.edited.contains("(duration: 3, sensing: (noise_std: 0.01), \n  name"),
            "{}",
            o.edited
        );
        // The commented-out `gain: 9` is untouched.
        assert!(o.edited.starts_with("// gain: 9\n"));
        assert_eq!(o.sets().len(), 4);
    }

    #[test]
    fn locations_map_back_to_the_file_or_name_the_set() {
        let p = Path::new("w.ron");
        let o = Overridden::apply(p, WORLD, &[set("controller.gain=-25.5"), set("name=\"longer name\"")]).unwrap();
        let gain = o.locate(&["controller", "gain"]);
        assert_eq!(gain.to_string(), "--set controller.gain=-25.5");
        // `robots` is after both edits on its own line: the original place.
        let robots = o.locate(&["robots"]);
        assert_eq!((robots.line, robots.col), (5, 3));
        let max_speed = o.locate(&["controller", "max_speed"]);
        let orig = crate::error::locate_field(p, WORLD, &["controller", "max_speed"]);
        assert_eq!(max_speed, orig);
    }

    /// An override before an earlier one moves that one's stretch by its
    /// length change. An edit covers `key: value`: `b=22222` then `a=100`
    /// (+2 bytes) give `(a: 100, b: 22222, c: 3)` with a's stretch at 1..7
    /// and b's at 9..17 (7..15 before a's edit); the `, ` between them (7,
    /// 8) is the original file's bytes 5 and 6, both ends of b's stretch
    /// are in b's `--set`, and the `,` after it (17) is the original's 11.
    /// Kills overrides.rs:170:21 (delete field `start`: the later edit
    /// keeps its unshifted start, so 7 lands in b and 16 past it).
    #[test]
    fn an_earlier_override_shifts_the_later_ones_stretch() {
        let p = Path::new("w.ron");
        let text = "(a: 1, b: 2, c: 3)";
        let o = Overridden::apply(p, text, &[set("b=22222"), set("a=100")]).unwrap();
        assert_eq!(o.edited, "(a: 100, b: 22222, c: 3)");
        let file = |off: usize| crate::error::offset_to_location(p, text, off);
        assert_eq!(o.location_of(7), file(5));
        assert_eq!(o.location_of(8), file(6));
        assert_eq!(o.location_of(9).to_string(), "--set b=22222");
        assert_eq!(o.location_of(16).to_string(), "--set b=22222");
        assert_eq!(o.location_of(17), file(11));
        assert_eq!(o.location_of(1).to_string(), "--set a=100");
        assert_eq!(o.location_of(0), file(0));
    }

    #[test]
    fn a_set_into_a_unit_value_is_refused_with_the_way_to_set_it_whole() {
        let e = Overridden::apply(Path::new("w.ron"), WORLD, &[set("dynamics.vehicle=\"x500\"")]).unwrap_err();
        assert!(
            e.to_string().starts_with(
                "--set dynamics.vehicle=\"x500\": cannot set `dynamics.vehicle`: `dynamics` is `Integrator`"
            ),
            "{e}"
        );
    }

    #[test]
    fn bad_set_syntax_is_refused() {
        for bad in ["gain", "=2", "controller..gain=2", "a.b=", "1x=2"] {
            assert!(bad.parse::<SetArg>().is_err(), "{bad}");
        }
    }

    /// A `--set` into a world file cut off after a field's colon (or in
    /// the whitespace after it) is no panic: the text is edited and the
    /// parse then reports where the file ends.
    #[test]
    fn a_set_into_a_file_cut_off_after_a_colon_does_not_panic() {
        for (text, edited) in [
            ("(dt:", "(dt: 0.5"),
            ("(a: 1, dt:   ", "(a: 1, dt: 0.5"),
            ("(a: 1,\n dt:\n", "(a: 1,\n dt: 0.5"),
            // Cut off in a name, in a value, after a string: inserted or replaced.
            ("(a: 1, dt", "(dt: 0.5, a: 1, dt"),
            ("(a: 1, dt ", "(dt: 0.5, a: 1, dt "),
            ("(a: 1, dt: 2", "(a: 1, dt: 0.5"),
            ("(name: \"w\"", "(dt: 0.5, name: \"w\""),
            ("(a: (b: 1", "(dt: 0.5, a: (b: 1"),
        ] {
            let o = Overridden::apply(Path::new("w.ron"), text, &[set("dt=0.5")]).unwrap();
            assert_eq!(o.edited, edited, "{text:?}");
        }
        let e = Overridden::apply(
            Path::new("w.ron"),
            "(dynamics: Integrator",
            &[set("dynamics.vehicle=1")],
        )
        .unwrap_err();
        assert!(e.to_string().contains("`dynamics` is `Integrator` in w.ron"), "{e}");
        let o = Overridden::apply(Path::new("w.ron"), "(a: (b: 1", &[set("a.b=2")]).unwrap();
        assert_eq!(o.edited, "(a: (b: 2");
    }

    /// The bracket closing the one at `open`, counted over all three
    /// kinds, skipping strings and comments; the end of the text if none.
    #[test]
    fn matching_close_skips_strings_and_comments_and_counts_every_bracket() {
        let t = "(a: (b), c: [1, {2}], s: \")\", // )\n d: 1)";
        let b = t.as_bytes();
        assert_eq!(matching_close(b, 0), t.len() - 1);
        assert_eq!(matching_close(b, 4), 6);
        assert_eq!(matching_close(b, t.find('[').unwrap()), t.find(']').unwrap());
        assert_eq!(matching_close(b, t.find('{').unwrap()), t.find('}').unwrap());
        assert_eq!(matching_close(b"(a: (b", 0), 6);
        assert_eq!(matching_close(b"(a: (b", 4), 6);
    }

    /// A field is a whole name at depth 0 followed (after any spaces) by a
    /// colon: not a value that spells it, not the end of a longer name, not
    /// a field of a nested structure.
    #[test]
    fn find_field_matches_whole_names_at_depth_zero_before_a_colon() {
        let t = "(max_speed: 2.0, a: dt, robots: R(seed: 1), gain  : 1.5, dt: 3)";
        let b = t.as_bytes();
        let to = t.len() - 1;
        let at = |s: &str| t.find(s).unwrap();
        assert_eq!(find_field(b, 1, to, "max_speed"), Some((1, at("2.0"), at("2.0") + 3)));
        assert_eq!(
            find_field(b, 1, to, "gain"),
            Some((at("gain"), at("1.5"), at("1.5") + 3))
        );
        assert_eq!(find_field(b, 1, to, "dt"), Some((at("dt: 3"), at("3)"), at("3)") + 1)));
        assert_eq!(
            find_field(b, 1, to, "robots"),
            Some((at("robots"), at("R(seed"), at("1)") + 2))
        );
        for absent in ["speed", "seed", "max", "a_", "R"] {
            assert_eq!(find_field(b, 1, to, absent), None, "{absent}");
        }
    }

    /// A value's span: from its first character (comments before it
    /// skipped) to its last, nested brackets and strings included, the
    /// separating comma, trailing comments and the closing bracket not.
    #[test]
    fn value_span_is_the_value_without_comments_or_its_separator() {
        for (t, v) in [
            ("(a: (1, [2, 3]), b: 3)", "(1, [2, 3])"),
            ("(a: /* was 2 */ 1.5 , b: 2)", "1.5"),
            ("(a: // old\n  1.5)", "1.5"),
            ("(a: \"x, y\" // c\n)", "\"x, y\""),
            ("(a: Some((b: 1)))", "Some((b: 1))"),
            ("(a: 1", "1"),
            ("(a:", ""),
            ("(a:  ", ""),
        ] {
            let b = t.as_bytes();
            let from = t.find(':').unwrap() + 1;
            let to = if t.ends_with(')') { t.len() - 1 } else { t.len() };
            let (s, e) = value_span(b, from, to);
            assert_eq!(&t[s..e], v, "{t:?}");
            if !v.is_empty() {
                assert_eq!(s, t.find(v).unwrap(), "{t:?}");
            }
        }
    }

    /// The `(` that opens a value's fields: its own, a variant's (spaces
    /// allowed before it), `Some`'s inner one; none for a unit variant, a
    /// list, a string or a number.
    #[test]
    fn struct_paren_opens_a_structure_a_variant_or_some() {
        for (t, want) in [
            ("Some((x: 1))", Some(5)),
            ("Some( (x: 1))", Some(6)),
            ("Some(3)", Some(4)),
            ("Random(count: 6, center: (0.0, 0.0, 0.0))", Some(6)),
            ("Random (count: 6)", Some(7)),
            ("(gain: 1.0)", Some(0)),
            ("Integrator", None),
            ("[(1.0, 2.0)]", None),
            ("\"(x)\"", None),
            ("2.0 (x)", None),
        ] {
            assert_eq!(struct_paren(t.as_bytes(), 0, t.len()), want, "{t}");
        }
    }

    /// Through `apply`: into `Some((…))`, past a comment before a
    /// structure, a name written with a space before its colon, a name that
    /// ends a longer one (added), a top-level name that is only nested
    /// (added at the top); a string is not a structure.
    #[test]
    fn sets_reach_into_some_and_past_comments() {
        let t = "(\n  name: \"w\",\n  controller: /* tuned */ (gain : 1.0, max_speed: 2.0),\n  comms: (radio: Some((rate: 100.0))),\n  robots: Random(count: 6, seed: 1),\n)\n";
        let sets = [
            set("comms.radio.range=4.0"),
            set("controller.gain=2"),
            set("controller.speed=3"),
            set("seed=7"),
        ];
        let o = Overridden::apply(Path::new("w.ron"), t, &sets).unwrap();
        assert_eq!(
            o.edited,
            "(seed: 7, \n  name: \"w\",\n  controller: /* tuned */ (speed: 3, gain: 2, max_speed: 2.0),\n  comms: (radio: Some((range: 4.0, rate: 100.0))),\n  robots: Random(count: 6, seed: 1),\n)\n"
        );
        let e = Overridden::apply(Path::new("w.ron"), t, &[set("name.first=1")]).unwrap_err();
        assert!(
            e.to_string().starts_with(
                "--set name.first=1: cannot set `name.first`: `name` is `\"w\"` in w.ron, not a structure with fields"
            ),
            "{e}"
        );
    }

    /// A later `--set` whose field holds an earlier one's edit and ends
    /// exactly where that edit ends (a file cut off inside the field), or
    /// starts where an earlier insertion starts and runs past it (an
    /// inserted value with an open bracket), absorbs it: the field's key
    /// then lies in the later `--set`, and a place after the edit maps back
    /// to the original file's end.
    #[test]
    fn a_set_over_an_earlier_sets_edit_absorbs_it() {
        let p = Path::new("w.ron");
        // "(a: (b: 1" → a.b=2 edits "b: 1" → "(a: (b: 2"; a=5 replaces
        // "a: (b: 2", which ends where the first edit ends → "(a: 5".
        let o = Overridden::apply(p, "(a: (b: 1", &[set("a.b=2"), set("a=5")]).unwrap();
        assert_eq!(o.edited, "(a: 5");
        assert_eq!(o.locate(&["a"]).to_string(), "--set a=5");
        // The edited text's end is the original's: 9 bytes, column 10.
        assert_eq!(o.location_of(5).to_string(), "w.ron:1:10");
        // "(b: 1)" → c=(1 inserts "c: (1, " → "(c: (1, b: 1)": the open
        // bracket runs the value of `c` to the end; c=3 replaces all of it
        // from the insertion's start → "(c: 3".
        let o = Overridden::apply(p, "(b: 1)", &[set("c=(1"), set("c=3")]).unwrap();
        assert_eq!(o.edited, "(c: 3");
        assert_eq!(o.locate(&["c"]).to_string(), "--set c=3");
        assert_eq!(o.location_of(5).to_string(), "w.ron:1:7");
    }

    /// A closing bracket at depth 0 ends a value (when the caller's range
    /// runs past the structure's end).
    #[test]
    fn value_span_stops_at_a_closing_bracket_at_depth_zero() {
        for (t, v) in [
            ("(a: 1.5) tail", "1.5"),
            ("(a: Some((b: 1))) tail", "Some((b: 1))"),
            ("[a: [1, 2]] tail", "[1, 2]"),
            ("{a: x } tail", "x"),
        ] {
            let b = t.as_bytes();
            let from = t.find(':').unwrap() + 1;
            let (s, e) = value_span(b, from, t.len());
            assert_eq!(&t[s..e], v, "{t:?}");
            assert_eq!(s, t.find(v).unwrap(), "{t:?}");
        }
    }
}
