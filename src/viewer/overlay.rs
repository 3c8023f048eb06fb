//! The overlay: one line over the scene with what the panel at the right
//! does not show, the mouse's part (orbit, zoom, the emulated pan's tilt).
//! The text is laid out as SVG and rasterised with the bundled font (resvg,
//! already used for the report's plots), then drawn as one textured
//! rectangle, made once per window.

/// The overlay's lines: the mouse's part for this session.
pub fn lines(replay: bool, emulated_hand: bool) -> Vec<String> {
    vec![if emulated_hand {
        "left drag: tilt the pan   right drag: orbit   wheel: zoom   (keys and the rest: the panel)".into()
    } else if replay {
        "drag: orbit   wheel: zoom   (keys, the scene and the figures: the panel)".into()
    } else {
        "drag: orbit   wheel: zoom   the remote's Home: rest position   (the rest: the panel)".into()
    }]
}

fn escape(s: &str) -> String {
    s.replace('&', "&amp;").replace('<', "&lt;").replace('>', "&gt;")
}

/// Line height and font size (px).
const LINE: u32 = 18;
const FONT_SIZE: u32 = 13;

/// The lines rasterised: width, height and straight-alpha RGBA rows from the top.
pub fn rasterise(lines: &[String], width: u32) -> Option<(u32, u32, Vec<[u8; 4]>)> {
    use resvg::{tiny_skia, usvg};
    let height = LINE * lines.len() as u32 + 8;
    let mut svg = format!(
        r#"<svg xmlns="http://www.w3.org/2000/svg" width="{width}" height="{height}"><rect width="100%" height="100%" fill="black" fill-opacity="0.55"/>"#
    );
    for (k, line) in lines.iter().enumerate() {
        let y = 4 + LINE * (k as u32 + 1) - 5;
        svg += &format!(
            r#"<text xml:space="preserve" x="8" y="{y}" font-family="DejaVu Sans" font-size="{FONT_SIZE}" fill="white">{}</text>"#,
            escape(line)
        );
    }
    svg += "</svg>";
    let tree = usvg::Tree::from_str(&svg, &crate::fonts::svg_options()).ok()?;
    let mut pixmap = tiny_skia::Pixmap::new(width, height)?;
    resvg::render(&tree, tiny_skia::Transform::default(), &mut pixmap.as_mut());
    let pixels = pixmap
        .pixels()
        .iter()
        .map(|p| {
            let c = p.demultiply();
            [c.red(), c.green(), c.blue(), c.alpha()]
        })
        .collect();
    Some((width, height, pixels))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_overlay_says_only_what_the_mouse_does_and_draws_text() {
        let l = lines(false, true);
        assert_eq!(l.len(), 1);
        assert!(l[0].starts_with("left drag: tilt the pan"), "{l:?}");
        assert!(lines(true, false)[0].starts_with("drag: orbit"));
        assert!(!lines(true, false)[0].contains("tilt"), "no tilting a replay");
        let (w, h, px) = rasterise(&l, 640).unwrap();
        assert_eq!((px.len() as u32, h), (w * h, LINE + 8));
        // white text on the dark box
        assert!(px.iter().filter(|p| p[0] > 200 && p[3] > 200).count() > 100);
    }
}
