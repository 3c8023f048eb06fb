//! The bundled font, the only one the overlay and the report's plots use,
//! so their text is the same on every machine.

const FONT: &[u8] = include_bytes!("../assets/fonts/DejaVuSans.ttf");

/// SVG options with the bundled font as the only one (the same text on every machine).
pub fn svg_options() -> resvg::usvg::Options<'static> {
    let mut opt = resvg::usvg::Options::default();
    opt.fontdb_mut().load_font_data(FONT.to_vec());
    opt.fontdb_mut().set_sans_serif_family("DejaVu Sans");
    opt.font_family = "DejaVu Sans".into();
    opt
}
