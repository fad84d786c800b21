//! cranetwin: a digital twin of a hydraulically actuated offshore knuckle-boom
//! crane on its vessel. See `ARCHITECTURE.md` for the module map.

pub mod app;
pub mod assets;
pub mod command;
pub mod control;
pub mod fmu;
pub mod hydraulics;
pub mod ipc;
pub mod mechanics;
pub mod model;
pub mod output;
pub mod plots;
pub mod render;
pub mod scene;
pub mod sea;
pub mod sim;
pub mod sweep;
