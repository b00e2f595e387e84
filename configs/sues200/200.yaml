# SUES-200 at 200 m: trained and evaluated on that altitude only, as the paper reports it.
_base_: ../university1652/full.yaml
run: {name: sues200_200}
data:
  _delete_: true
  type: sues200
  root: data/SUES-200-512x512             # the split layout: Training/<h>/..., Testing/<h>/...
  prompts_root: data/sues200/prompts
  priors_root: data/sues200/priors
  altitudes: [200]
  val_places: 10
  transform:
    drone: {size: 256, hflip: 0.5}
    satellite: {size: 256}
    prompt: {size: 256}
