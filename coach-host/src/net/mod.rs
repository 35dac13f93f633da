//! Network I/O with the league's tools: FIRASim's vision and command protocol, VSSReferee's calls
//! and placements, over UDP (multicast joined on a chosen interface, loopback in tests).
//!
//! | module | what it is |
//! |---|---|
//! | [`fira`] | FIRASim's protobuf messages |
//! | [`vssref`] | VSSReferee's protobuf messages |
//! | [`socket`] | `scheme://ADDR:PORT` endpoints, multicast receivers and senders |
//! | [`vision`] | vision datagrams into coach-core raw frames, skips counted |
//! | [`referee`] | referee calls as a team sees them, placements back |
//! | [`command`] | wheel commands out: the output trait, FIRASim packets |
//! | [`sim_server`] | `coach sim-server`: our simulator speaking FIRASim and VSSReferee |
//!
//! Nothing here panics on bytes from the network.

pub mod command;
pub mod fira;
pub mod referee;
pub mod sim_server;
pub mod socket;
pub mod vision;
pub mod vssref;
