# python -m suite.run agent=NAME split=SPLIT [dataset=r2r_mini] [episodes=N] [num_envs=K] [seed=S]
#                    [env.allow_sliding=false]   (the no-sliding track; default: R2R-CE sliding)
defaults:
  - dataset: r2r_mini
  - house: default
  - convert: default
  - env: default
  - robot: default
  - wsmgmap: default      # options of agent=wsmgmap (variant and checkpoint follow them)
  - _self_
  - override hydra/job_logging: stdout
  - override hydra/hydra_logging: disabled

agent: wsmgmap
agent_args: {}
variant: ${variant_name:${agent}}   # results-store variant; WS-MGMap's follows its wsmgmap.* options
split: val_seen
episodes: null
num_envs: ${cpu_count:}   # worker processes (local) or Ray actors (backend=ray); default: one per core
backend: local        # local (process pool) | ray (pip install '.[ray]')
ray_address: null     # join this Ray cluster (HOST:PORT); null = start Ray on this machine
ray_chunk: 8          # episodes per Ray task (a dead worker's chunk is re-run)
seed: 0
mode: eval            # eval | inference (writes VLN-CE style predictions, for the test split)
video: false
resume: true          # reuse this run folder's finished episodes; false discards them (required when the agent changed)
data_dir: ${oc.env:SUITE_DATA_DIR,data}
results_store: ${data_dir}/results.sqlite

hydra:
  run:
    dir: outputs/runs/${dataset.name}/${rule_name:${env.allow_sliding}}/${split}/${agent}${variant_tag:${agent}}
  output_subdir: .hydra
