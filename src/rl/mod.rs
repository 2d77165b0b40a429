//! The reinforcement-learning side: one car's episode (action, observation, reward, episode end),
//! the batch of many cars, the per-episode fault sampler and domain randomisation, and the
//! reference controllers driving a batch like an agent.

pub mod batch;
pub mod env;
pub mod fault_sampler;
pub mod policy;
pub mod randomisation;
