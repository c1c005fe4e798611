//! Where in a scene's text an error belongs: the 1-based line of a key in a table, of a value,
//! and of a toml deserialisation error, with the table and field named in the message.

/// The 1-based line where `key = ...` is first written in `text`.
pub fn find_line(text: &str, key: &str) -> Option<usize> {
    if key.is_empty() {
        return None;
    }
    text.lines()
        .position(|l| {
            let t = l.trim_start();
            t.strip_prefix(key)
                .is_some_and(|rest| rest.trim_start().starts_with('='))
        })
        .map(|i| i + 1)
}

/// A table of a TOML text, by lines: the top level (`name` empty), a `[name]` table or one
/// `[[name]]` element.
#[derive(Clone, Debug)]
struct Section<'a> {
    /// Table name, "" for the top level.
    name: &'a str,
    /// 0-based position among the sections of the same name (the element of an array of tables).
    index: usize,
    /// 0-based line of the header (the top level has none).
    header: Option<usize>,
    /// 0-based lines `[start, end)` of the body.
    start: usize,
    end: usize,
}

impl Section<'_> {
    /// "[material] ", "[[boundary]] #2 " or "" for the top level.
    fn label(&self, text: &str) -> String {
        match self.header.and_then(|h| text.lines().nth(h)) {
            Some(l) if l.trim_start().starts_with("[[") => {
                format!("[[{}]] #{} ", self.name, self.index + 1)
            }
            Some(_) => format!("[{}] ", self.name),
            None => String::new(),
        }
    }
}

/// The table name of a header line `[name]` or `[[name]]` (comments allowed after it).
fn header_name(line: &str) -> Option<&str> {
    let t = line.trim();
    let (inner, rest) = if let Some(r) = t.strip_prefix("[[") {
        let i = r.find("]]")?;
        (&r[..i], &r[i + 2..])
    } else {
        let r = t.strip_prefix('[')?;
        let i = r.find(']')?;
        (&r[..i], &r[i + 1..])
    };
    let inner = inner.trim();
    let rest = rest.trim();
    let valid = !inner.is_empty()
        && inner
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || matches!(c, '_' | '-' | '.'));
    (valid && (rest.is_empty() || rest.starts_with('#'))).then_some(inner)
}

/// The key of a `key = value` line.
fn key_of(line: &str) -> Option<&str> {
    let t = line.trim_start();
    let n = t
        .find(|c: char| !(c.is_ascii_alphanumeric() || c == '_' || c == '-'))
        .unwrap_or(t.len());
    (n > 0 && t[n..].trim_start().starts_with('=')).then(|| &t[..n])
}

/// The value of a one-line `key = value` (None for multi-line values).
fn value_of(line: &str) -> Option<toml::Value> {
    let (_, rest) = line.split_once('=')?;
    toml::from_str::<toml::Table>(&format!("v = {rest}"))
        .ok()?
        .remove("v")
}

fn sections(text: &str) -> Vec<Section<'_>> {
    let lines: Vec<&str> = text.lines().collect();
    let mut out = vec![Section {
        name: "",
        index: 0,
        header: None,
        start: 0,
        end: lines.len(),
    }];
    for (i, l) in lines.iter().enumerate() {
        if let Some(name) = header_name(l) {
            if let Some(last) = out.last_mut() {
                last.end = i;
            }
            let index = out.iter().filter(|s| s.name == name).count();
            out.push(Section {
                name,
                index,
                header: Some(i),
                start: i + 1,
                end: lines.len(),
            });
        }
    }
    out
}

/// The 1-based line of `key = ...` in the table `section` ("" for the top level; `index`
/// selects the element of an array of tables, `None` the first table that has the key).
pub(crate) fn key_line(
    text: &str,
    section: &str,
    index: Option<usize>,
    key: &str,
) -> Option<usize> {
    if key.is_empty() {
        return None;
    }
    let lines: Vec<&str> = text.lines().collect();
    sections(text)
        .iter()
        .filter(|s| s.name == section && index.is_none_or(|i| s.index == i))
        .find_map(|s| (s.start..s.end).find(|&i| key_of(lines[i]) == Some(key)))
        .map(|i| i + 1)
}

/// The 1-based line of `key = "value"` anywhere in the text.
pub(crate) fn value_line(text: &str, key: &str, value: &str) -> Option<usize> {
    text.lines()
        .position(|l| {
            key_of(l) == Some(key) && value_of(l).is_some_and(|v| v.as_str() == Some(value))
        })
        .map(|i| i + 1)
}

/// Whether a TOML value is (or, in an array, contains) what serde describes as `unexpected`
/// (`string "soft"`, `integer `3``, `floating point `0.5``, `boolean `true``, `sequence`,
/// `map`).
fn is_unexpected(v: &toml::Value, unexpected: &str) -> bool {
    let quoted = |prefix: &str| {
        unexpected
            .strip_prefix(prefix)
            .and_then(|r| r.strip_prefix('`'))
            .and_then(|r| r.strip_suffix('`'))
    };
    match v {
        toml::Value::Array(a) => {
            unexpected == "sequence" || a.iter().any(|x| is_unexpected(x, unexpected))
        }
        toml::Value::Table(_) => unexpected == "map",
        toml::Value::String(s) => unexpected == format!("string {s:?}"),
        toml::Value::Integer(i) => quoted("integer ") == Some(&i.to_string()),
        toml::Value::Float(f) => {
            quoted("floating point ").and_then(|r| r.parse::<f64>().ok()) == Some(*f)
        }
        toml::Value::Boolean(b) => quoted("boolean ") == Some(&b.to_string()),
        toml::Value::Datetime(_) => false,
    }
}

/// Whether a TOML value is (or contains) an array of length `n`.
fn has_array_of_len(v: &toml::Value, n: usize) -> bool {
    match v {
        toml::Value::Array(a) => a.len() == n || a.iter().any(|x| has_array_of_len(x, n)),
        _ => false,
    }
}

/// The text between `prefix` and the next backtick.
fn backticked<'m>(message: &'m str, prefix: &str) -> Option<&'m str> {
    let r = &message[message.find(prefix)? + prefix.len()..];
    Some(&r[..r.find('`')?])
}

/// Line and message (naming the table and the field) of a toml deserialisation error.
pub(crate) fn locate_toml_error(text: &str, e: &toml::de::Error) -> (Option<usize>, String) {
    let message = e.message().trim().to_string();
    let Some(span) = e.span() else {
        return (None, message);
    };
    let lines: Vec<&str> = text.lines().collect();
    let start = span.start.min(text.len());
    let mut line = text.get(..start).map_or(0, |t| t.matches('\n').count());
    let secs = sections(text);
    let Some(sec) = secs
        .iter()
        .rev()
        .find(|s| s.header.is_none_or(|h| h <= line))
    else {
        return (Some(line + 1), message);
    };
    let body = sec.start..sec.end.min(lines.len());
    let mut key = None;
    if sec.header == Some(line) {
        // An error inside an internally tagged table is reported at its header: find the field.
        let field = backticked(&message, "unknown field `");
        let unexpected = ["invalid type: ", "invalid value: "].iter().find_map(|p| {
            let r = &message[message.find(p)? + p.len()..];
            Some(r.split(", expected").next().unwrap_or(r))
        });
        let length = backticked(&format!("{message}`"), "invalid length ")
            .and_then(|r| r.split(',').next())
            .and_then(|n| n.trim().parse::<usize>().ok());
        let found = body.clone().find(|&i| {
            let Some(k) = key_of(lines[i]) else {
                return false;
            };
            if let Some(f) = field {
                return k == f;
            }
            let Some(v) = value_of(lines[i]) else {
                return false;
            };
            match (unexpected, length) {
                (Some(u), _) => is_unexpected(&v, u),
                (None, Some(n)) => has_array_of_len(&v, n),
                _ => false,
            }
        });
        if let Some(i) = found {
            line = i;
            key = key_of(lines[i]);
        }
    } else {
        // The span is on a key or a value: its key is on this line or, inside a multi-line
        // value, on the closest line above.
        key = (sec.start.min(line)..=line)
            .rev()
            .find_map(|i| lines.get(i).and_then(|l| key_of(l)));
    }
    let field = match key {
        Some(k) if !message.contains(&format!("`{k}`")) => format!("{k}: "),
        _ => String::new(),
    };
    // an unknown table (`[solvr]`) is an unknown field of the top level, not of itself
    let label = if backticked(&message, "unknown field `") == Some(sec.name) {
        String::new()
    } else {
        sec.label(text)
    };
    (Some(line + 1), format!("{label}{field}{message}"))
}
