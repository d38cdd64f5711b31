//! What both nodes are built on, the part rcl gives a C++ node: the
//! command line and its parameter file, the parameter table, the node with
//! its spinner, logging and signals, the topics' names and QoS, and who is
//! who on the graph.

pub mod args;
pub mod environment;
pub mod graph;
pub mod identity;
pub mod logging;
pub mod middleware_log;
pub mod node;
pub mod params;
pub mod params_file;
pub mod ratelimit;
pub mod signals;
pub mod topics;
pub mod values;
