# python -m leaderboard.tables [rule=sliding|no_sliding] [format=md|latex|csv|html] [dataset=NAME] [out=PATH]
#                              [comparison_split=val_unseen|test]
defaults:
  - dataset: r2r_mini
  - _self_
  - override hydra/job_logging: stdout
  - override hydra/hydra_logging: disabled

rule: sliding           # the track: sliding (R2R-CE rule, default; the paper's rows) | no_sliding
format: md              # md | latex | csv | html (html embeds the plots as base64 PNGs)
out: null               # a file to write; null prints to stdout
tables: all             # all, or one / a list of: table1 test ablation_map ablation_aux
                        # ablation_feature_layer ablation_hallucination ablation_dagger rxr
                        # localisation orderings seeds endings ambiguity path_length houses
full_split_only: true   # skip runs limited with episodes=N (a prefix of the split)
ci: pm                  # pm ("38.9 ±2.1", half-width) | interval ("[36.8, 41.0]") | none
bootstrap:
  resamples: 1000
  seed: 0
  level: 0.95
plots_dir: null         # also write the breakdown PNGs here (any format)
comparison_split: val_unseen   # the split the orderings and seeds tables compare on (the paper's);
                               # test: does a val_unseen verdict hold on held-out goals too?
breakdown_splits: [val_seen, val_unseen]
length_bins: [5, 10, 15, 20]          # inner edges in metres: <5, 5-10, ..., 20+
length_key: geodesic_distance         # or path_length (reference path length)
data_dir: ${oc.env:SUITE_DATA_DIR,data}
results_store: ${data_dir}/results.sqlite

hydra:
  output_subdir: null
  run:
    dir: .
