//! Read-only blocks of a panel (tables of numbers, read-out lists) written as HTML text and
//! set as one element's `inner_html`. A Leptos view of a table is a distinct type per cell
//! and closure, and its rendering code costs the page's wasm kilobytes per table; the text is
//! one small function. Every value goes through [`esc`] or is a number.

use crate::format::sig;
use leptos::prelude::*;

/// A `<select>` (id and test id `id`) of (value, label) options whose selection follows
/// `selected` and whose change calls `on_change` with the value. One function for every
/// picker of the page: its types are erased, so it is compiled once.
pub fn picker(
    id: &'static str,
    items: Vec<(String, String)>,
    selected: Signal<String>,
    on_change: Callback<String>,
) -> impl IntoView {
    let now = selected.get_untracked();
    let html: String = items
        .iter()
        .map(|(v, label)| {
            format!(
                "<option value=\"{}\"{}>{}</option>",
                esc(v),
                if *v == now { " selected" } else { "" },
                esc(label)
            )
        })
        .collect();
    view! {
        <select id=id data-testid=id inner_html=html prop:value=move || selected.get()
            on:change=move |ev| on_change.run(event_target_value(&ev))></select>
    }
}

/// The picker items of typed values: (id, label) each.
pub fn items<T: Copy>(
    all: impl IntoIterator<Item = T>,
    id: impl Fn(T) -> String,
    label: impl Fn(T) -> String,
) -> Vec<(String, String)> {
    all.into_iter().map(|t| (id(t), label(t))).collect()
}

/// Text made safe to put in HTML (file names, labels and messages may be the user's).
pub fn esc(t: &str) -> String {
    let mut out = String::with_capacity(t.len());
    for ch in t.chars() {
        match ch {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&#39;"),
            c => out.push(c),
        }
    }
    out
}

/// One read-out of a `<dl>`: its label, test id, exact value (`data-value`, none when
/// absent) and the text shown ("—" when the text is empty).
pub struct Readout<'a> {
    /// The `<dt>`.
    pub label: &'a str,
    /// The `<dd>`'s `data-testid`.
    pub testid: &'a str,
    /// The exact value.
    pub value: Option<String>,
    /// What a person reads.
    pub text: String,
}

/// The `<dt>`/`<dd>` pairs of a read-out list (set as the `<dl>`'s `inner_html`).
pub fn readouts(items: &[Readout<'_>]) -> String {
    items
        .iter()
        .map(|r| {
            format!(
                "<dt>{}</dt><dd data-testid=\"{}\"{}>{}</dd>",
                esc(r.label),
                r.testid,
                r.value
                    .as_ref()
                    .map(|v| format!(" data-value=\"{}\"", esc(v)))
                    .unwrap_or_default(),
                if r.text.is_empty() {
                    "—".to_string()
                } else {
                    esc(&r.text)
                }
            )
        })
        .collect()
}

/// A number cell: the exact value in `data-value`, `digits` significant digits shown, then
/// `extra` (already HTML); "—" when there is no value.
pub fn num_cell(v: Option<f64>, digits: usize, extra: &str) -> String {
    match v {
        Some(v) => format!(
            "<td class=\"num\" data-value=\"{v}\">{}{extra}</td>",
            sig(v, digits)
        ),
        None => "<td class=\"num\">—</td>".into(),
    }
}

/// A 2×2 matrix in a figure (cells `{id}-{i}{j}` carry `data-value`; "—" without one).
pub fn matrix(id: &str, caption: &str, m: Option<&[[f64; 2]; 2]>) -> String {
    let mut h = format!(
        "<figure><figcaption>{}</figcaption><table class=\"matrix\" data-testid=\"{id}\"><tbody>",
        esc(caption)
    );
    for i in 0..2 {
        h += "<tr>";
        for j in 0..2 {
            h += &match m {
                Some(m) => format!(
                    "<td class=\"num\" data-testid=\"{id}-{i}{j}\" data-value=\"{}\">{}</td>",
                    m[i][j],
                    sig(m[i][j], 5)
                ),
                None => {
                    format!("<td class=\"num\" data-testid=\"{id}-{i}{j}\" data-value=\"\">—</td>")
                }
            };
        }
        h += "</tr>";
    }
    h + "</tbody></table></figure>"
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn markup_in_names_is_text() {
        assert_eq!(
            esc("<img src=x onerror=\"alert(1)\">&'"),
            "&lt;img src=x onerror=&quot;alert(1)&quot;&gt;&amp;&#39;"
        );
        let cell = num_cell(Some(1.0 / 3.0), 3, "");
        assert!(cell.contains("data-value=\"0.3333333333333333\"") && cell.contains(">0.333<"));
        assert_eq!(num_cell(None, 3, ""), "<td class=\"num\">—</td>");
        let m = matrix("d", "D <1>", Some(&[[1.0, 2.0], [3.0, 4.0]]));
        assert!(matrix("e", "", None).contains("data-testid=\"e-01\" data-value=\"\">—<"));
        assert!(m.contains("data-testid=\"d-10\" data-value=\"3\"") && m.contains("D &lt;1&gt;"));
    }
}
