//! The reinforcement-learning side: one car's episode (action, observation, reward, episode end),
//! the batch of many cars, the per-episode fault sampler and domain randomisation, the reference
//! controllers driving a batch like an agent, and the comparison of env configurations that
//! snapshots are checked by.

pub mod batch;
pub mod config_compare;
pub mod env;
pub mod fault_sampler;
pub mod policy;
pub mod randomisation;
