# Table of contents. Chapter N lives in notebooks/NN_topic.md (a MyST Markdown notebook).
format: jb-book
root: book/intro
parts:
  - caption: Foundations
    numbered: true
    chapters:
      - file: notebooks/01_task
      - file: notebooks/02_mdps
      - file: notebooks/03_model_free
      - file: notebooks/04_dqn
  - caption: Learning and mapping
    numbered: true
    chapters:
      - file: notebooks/05_ddpg
      - file: notebooks/06_particle_filters
      - file: notebooks/07_rbpf_slam
  - caption: The thesis's method and its results
    numbered: true
    chapters:
      - file: notebooks/08_reward_shaping
      - file: notebooks/09_exploration
      - file: notebooks/10_results
        sections:
          - file: notebooks/10_1_exp1
          - file: notebooks/10_2_exp2
          - file: notebooks/10_3_exp3
          - file: notebooks/10_4_exp4
          - file: notebooks/10_5_sim2real
  - caption: Beyond the simulator
    numbered: true
    chapters:
      - file: notebooks/11_sim_to_real
  - caption: Appendices
    chapters:
      - file: book/appendix_usage
        sections:
          - file: book/appendix_usage_simulator
          - file: book/appendix_usage_rl
          - file: book/appendix_usage_training
          - file: book/appendix_usage_figures
          - file: book/appendix_usage_sim2real
          - file: book/appendix_usage_labs
          - file: book/appendix_usage_config
      - file: book/appendix_design
  - caption: Labs
    chapters:
      - file: labs/01-mdp/lab
      - file: labs/02-dqn/lab
      - file: labs/03-ddpg/lab
      - file: labs/04-particle-filter/lab
      - file: labs/05-reward-shaping/lab
      - file: labs/06-exploration-noise/lab
      - file: labs/07-sim2real/lab
  - caption: About this book
    chapters:
      - file: book/notation
      - file: book/glossary
      - file: book/teaching
      - file: book/bibliography
