site_name: pamdp
site_description: Solve parameterised-action MDPs with ordinary, unmodified Stable-Baselines3 agents.
docs_dir: docs
site_dir: site
strict: true
exclude_docs: |
  hooks/
validation:
  omitted_files: warn
  absolute_links: warn
  unrecognized_links: warn
  anchors: warn

theme:
  name: material
  features:
    - navigation.sections
    - navigation.top
    - content.code.copy
    - search.suggest

hooks:
  - docs/hooks/results.py

plugins:
  - search
  - mkdocstrings:
      handlers:
        python:
          paths: [src]
          options:
            docstring_style: sphinx
            show_source: false
            show_root_heading: true
            show_root_full_path: false
            members_order: source
            show_signature_annotations: true
            separate_signature: true
            merge_init_into_class: true
            filters: ["!^_"]

markdown_extensions:
  - admonition
  - attr_list
  - md_in_html
  - tables
  - toc:
      permalink: true
  - pymdownx.superfences
  - pymdownx.highlight
  - pymdownx.inlinehilite
  - pymdownx.details

nav:
  - Home: index.md
  - Guide:
      - Install: guide/install.md
      - Quick start: guide/quickstart.md
      - How the two agents learn together: guide/coordination.md
      - Presets: guide/presets.md
      - Normalisation: normalization.md
      - Tips: guide/tips.md
  - Environments: environments.md
  - Experiments:
      - Train, sweep, resume, watch: experiments.md
      - What pamdp report computes: report.md
  - Tuning:
      - pamdp tune: tuning.md
      - "Study: Platform PPO-SAC": tune/platform-ppo-sac/report.md
      - "Study: Platform DQN-SAC": tune/platform-dqn-sac/report.md
      - "Study: Platform PPO-PPO": tune/platform-ppo-ppo/report.md
      - "Study: Goal DQN-SAC": tune/goal-dqn-sac/report.md
      - "Study: Goal DQN-SAC around the block": tune/goal-dqn-sac-around/report.md
      - "Study: Goal PPO-SAC": tune/goal-ppo-sac/report.md
      - "Study: Goal QR-DQN-SAC": tune/goal-qrdqn-sac/report.md
  - Errors: errors.md
  - Baselines:
      - Overview: baselines.md
      - H-PPO: hppo.md
      - Hybrid SAC: hsac.md
  - Results:
      - Every run: results.md
      - "The race: every method, side by side": race.md
      - "Platform: why a seed stops at the last gap": platform-last-gap.md
      - "Moving and Sliding: the agent's frame": moving-sliding.md
  - History:
      - Lab notebook: history.md
      - The sweep before the coordination change: sweep_report.md
  - Development: development.md
  - API reference:
      - Overview: api/index.md
      - HybridPolicy: api/hybrid.md
      - Views: api/views.md
      - PamdpToMdp and wrappers: api/wrappers.md
      - Spaces: api/spaces.md
      - Algorithms and pairs: api/algos.md
      - Presets: api/presets.md
      - Baselines: api/baselines.md
      - Environments: api/envs.md
      - Agent contract and evaluation: api/base.md
