model_checkpoint:
  _target_: lightning.pytorch.callbacks.ModelCheckpoint
  dirpath: ${paths.output_dir}/checkpoints
  filename: "epoch{epoch:03d}-ap{val/AP:.3f}"
  auto_insert_metric_name: false
  monitor: val/AP
  mode: max
  save_last: true
  save_top_k: 1
  enable_version_counter: false   # interrupt_checkpoint writes last.ckpt too: overwrite it, never last-v1.ckpt
learning_rate_monitor:
  _target_: lightning.pytorch.callbacks.LearningRateMonitor
  logging_interval: step
# last.ckpt every N training steps, whatever the validation interval, and on SIGTERM / Ctrl+C (then the
# run stops with exit code 143 / 130 and says how to resume). null: only on the signal.
interrupt_checkpoint:
  _target_: trailtr_pl.interrupt.InterruptCheckpoint
  dirpath: ${paths.output_dir}/checkpoints
  every_n_steps: 200
