//! `--window`: the two readings of the paper's ten-minute window, shared by `baton generate
//! grid` and `baton experiment fig6`.

use baton_sim::generate::WindowReading;
use clap::ValueEnum;

/// What the ten-minute window bounds. The paper (Section VI-B): "Each item is given a small
/// time window of ten minutes for delivery. This is a very tight window: for some items it is
/// not even physically possible to deliver the item in time. [...] The scheduler is informed of
/// each request half an hour before the time window begins (or immediately if the start of the
/// window falls within the first half hour)."
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, ValueEnum)]
pub enum Window {
    /// The whole trip lies in the window: pickup no earlier than its start m_S, delivery by
    /// m_S + 10 (Baton's reading since the first experiment).
    #[default]
    PickupAndDelivery,
    /// Only the delivery: the item may be picked up once it is requested (30 minutes before
    /// m_S, or at 0) and is delivered within [m_S, m_S + 10].
    Delivery,
}

impl From<Window> for WindowReading {
    fn from(w: Window) -> Self {
        match w {
            Window::PickupAndDelivery => WindowReading::PickupAndDelivery,
            Window::Delivery => WindowReading::Delivery,
        }
    }
}
