//! Legends in a column of their own beside the plot, so that no legend
//! covers data, whatever the data do.

use super::Area;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

/// How an entry is marked: a line (a series) or a filled box (a bar).
#[derive(Clone, Copy)]
pub enum Mark {
    Line,
    Box,
}

/// One legend entry.
pub struct Entry {
    pub name: String,
    pub colour: RGBColor,
    pub mark: Mark,
}

impl Entry {
    pub fn line(name: impl Into<String>, colour: RGBColor) -> Self {
        Self {
            name: name.into(),
            colour,
            mark: Mark::Line,
        }
    }
}

/// Left of the names: the mark and the gaps around it (px).
const MARK_SPACE: u32 = 34;

/// The width a column needs for `names` at `font` px (sans-serif averages
/// about 0.55 em a character), between 60 and 240 px.
pub fn width<'a>(names: impl IntoIterator<Item = &'a str>, font: u32) -> u32 {
    let chars = names
        .into_iter()
        .map(|n| n.chars().count())
        .max()
        .unwrap_or(0) as f64;
    (MARK_SPACE + (0.55 * font as f64 * chars).ceil() as u32 + 8).clamp(60, 240)
}

/// `area` split into the plot and a legend column `width` px wide at its right.
pub fn split<'a>(area: &Area<'a>, width: u32) -> (Area<'a>, Area<'a>) {
    let total = area.dim_in_pixel().0;
    area.split_horizontally(total.saturating_sub(width))
}

/// The entries, one a row from `top` px down the column.
pub fn draw(column: &Area, entries: &[Entry], font: u32, top: i32) -> anyhow::Result<()> {
    let row = (font as f64 * 1.5).round() as i32;
    let style = TextStyle::from(("sans-serif", font).into_font())
        .color(&BLACK)
        .pos(Pos::new(HPos::Left, VPos::Center));
    for (i, e) in entries.iter().enumerate() {
        let y = top + i as i32 * row;
        match e.mark {
            Mark::Line => column.draw(&PathElement::new(
                vec![(6, y), (26, y)],
                e.colour.stroke_width(2),
            ))?,
            Mark::Box => column.draw(&Rectangle::new(
                [(10, y - 5), (22, y + 5)],
                e.colour.filled(),
            ))?,
        }
        column.draw(&Text::new(
            e.name.clone(),
            (MARK_SPACE as i32, y),
            style.clone(),
        ))?;
    }
    Ok(())
}
