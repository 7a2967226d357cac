//! burn, behind the `gpu` feature: the engine on a GPU
//! ([`TrainDevice::Cuda`](crate::TrainDevice::Cuda) /
//! [`TrainDevice::Wgpu`](crate::TrainDevice::Wgpu), with the `cuda` /
//! `wgpu` features) and the autodiff oracle the CPU engine's tests check
//! their gradients, optimizer bits and epochs against. The default build
//! trains on [`crate::cpu`] alone and compiles none of this.

mod engine;
mod fused;
mod keras;
mod loss;
pub(crate) mod net;
#[cfg(test)]
mod tests;

pub(crate) use engine::BurnEngine;
// For `cpu::burn_checks`, public for tests/cpu_kernels.rs.
pub(crate) use engine::{PartGrads, part_gradients, tensor2};
pub use keras::{KerasOptimizer, KerasState};
