//! The equations the panels show, as MathML (Chromium and Firefox draw it natively and expose
//! it to screen readers, so the page carries no math library and no second text of each).
//! Each is set as a block's `inner_html`.

/// Eq 5.5: the X channel as the thesis identified it, with the damping c the plant panel moves.
pub const PLANT: &str = "<math display=\"block\"><mrow><mi>G</mi><mo>(</mo><mi>s</mi><mo>)</mo><mo>=</mo><mfrac><mn>3197</mn><mrow><msup><mi>s</mi><mn>2</mn></msup><mo>+</mo><mi>c</mi><mi>s</mi><mo>+</mo><mn>171.2</mn></mrow></mfrac><mtext>&#8195;(eq 5.5)</mtext></mrow></math>";

/// Eq 4.4: the lead-lag on each axis.
pub const LEAD_LAG: &str = "<math display=\"block\"><mrow><mi>C</mi><mo>(</mo><mi>s</mi><mo>)</mo><mo>=</mo><mfrac><mrow><msup><mi>s</mi><mn>2</mn></msup><mo>+</mo><msub><mi>α</mi><mn>1</mn></msub><mi>s</mi><mo>+</mo><msub><mi>α</mi><mn>2</mn></msub></mrow><mrow><msup><mi>s</mi><mn>2</mn></msup><mo>+</mo><msub><mi>α</mi><mn>3</mn></msub><mi>s</mi><mo>+</mo><msub><mi>α</mi><mn>4</mn></msub></mrow></mfrac><mtext>&#8195;(eq 4.4)</mtext></mrow></math>";

/// Eqs 4.9–4.12: the time-domain costs of the error e(t) over the horizon T.
pub const COSTS: &str = "<math display=\"block\"><mrow><mi>ISE</mi><mo>=</mo><msubsup><mo>∫</mo><mn>0</mn><mi>T</mi></msubsup><msup><mi>e</mi><mn>2</mn></msup><mi>d</mi><mi>t</mi><mo>,</mo><mspace width=\"1em\"/><mi>IAE</mi><mo>=</mo><msubsup><mo>∫</mo><mn>0</mn><mi>T</mi></msubsup><mo>|</mo><mi>e</mi><mo>|</mo><mi>d</mi><mi>t</mi><mo>,</mo><mspace width=\"1em\"/><mi>ITSE</mi><mo>=</mo><msubsup><mo>∫</mo><mn>0</mn><mi>T</mi></msubsup><mi>t</mi><msup><mi>e</mi><mn>2</mn></msup><mi>d</mi><mi>t</mi><mo>,</mo><mspace width=\"1em\"/><mi>ITAE</mi><mo>=</mo><msubsup><mo>∫</mo><mn>0</mn><mi>T</mi></msubsup><mi>t</mi><mo>|</mo><mi>e</mi><mo>|</mo><mi>d</mi><mi>t</mi><mtext>&#8195;(eqs 4.9–4.12)</mtext></mrow></math>";

/// Eq 2.10: the static decoupler from the plant's DC gains.
pub const DECOUPLER: &str = "<math display=\"block\"><mrow><mi>D</mi><mo>=</mo><mrow><mo>[</mo><mtable><mtr><mtd><mn>1</mn></mtd><mtd><mo>−</mo><mfrac><mrow><msub><mi>G</mi><mi>XY</mi></msub><mo>(</mo><mn>0</mn><mo>)</mo></mrow><mrow><msub><mi>G</mi><mi>XX</mi></msub><mo>(</mo><mn>0</mn><mo>)</mo></mrow></mfrac></mtd></mtr><mtr><mtd><mo>−</mo><mfrac><mrow><msub><mi>G</mi><mi>YX</mi></msub><mo>(</mo><mn>0</mn><mo>)</mo></mrow><mrow><msub><mi>G</mi><mi>YY</mi></msub><mo>(</mo><mn>0</mn><mo>)</mo></mrow></mfrac></mtd><mtd><mn>1</mn></mtd></mtr></mtable><mo>]</mo></mrow><mtext>&#8195;(eq 2.10)</mtext></mrow></math>";

/// Eq 1.2: the acceleration the control current measures.
pub const ESTIMATE: &str = "<math display=\"block\"><mrow><mover><mi>a</mi><mo>^</mo></mover><mo>=</mo><mfrac><mrow><msub><mi>k</mi><mi>F</mi></msub><mspace width=\"0.17em\"/><msub><mi>i</mi><mi>c</mi></msub></mrow><mi>M</mi></mfrac><mtext>&#8195;(eq 1.2)</mtext></mrow></math>";

#[cfg(test)]
mod tests {
    /// Each equation is one balanced `<math>` element (the page sets it as HTML).
    #[test]
    fn equations_are_balanced_mathml() {
        for eq in [
            super::PLANT,
            super::LEAD_LAG,
            super::COSTS,
            super::DECOUPLER,
            super::ESTIMATE,
        ] {
            assert!(eq.starts_with("<math display=\"block\">") && eq.ends_with("</math>"));
            for tag in [
                "mrow", "mfrac", "msub", "msup", "mtable", "mtr", "mtd", "mtext",
            ] {
                let open = eq.matches(&format!("<{tag}>")).count();
                let close = eq.matches(&format!("</{tag}>")).count();
                assert_eq!(open, close, "{tag} in {eq}");
            }
        }
    }
}
