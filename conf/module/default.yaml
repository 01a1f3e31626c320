_target_: trailtr_pl.lit_module.TrailTRModule
# AdamW with MapTRv2's figures; the backbone learns 10x slower.
lr: 6.0e-4
weight_decay: 0.01
backbone_lr_mult: 0.1
warmup_steps: 500
warmup_start_factor: 0.3333
min_lr_ratio: 1.0e-3
fused_optimizer: true     # one fused AdamW kernel: 9 ms a step on 2 CPU cores instead of 51 ms
grid: ${grid}                # tile size (metres of the predictions) and the metric's mask resolution
num_preview_tiles: 4
