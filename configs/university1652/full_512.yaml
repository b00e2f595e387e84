# The paper's method at 512 px input (the SD VAE's latents are 64 x 64).
_base_: full.yaml
run: {name: u1652_full_512}
data:
  transform:
    drone: {size: 512}
    satellite: {size: 512}
    prompt: {size: 512}
render:
  finish: {output_size: 512}
train:
  loader: {batch_size: 4}
  accumulate: 2
