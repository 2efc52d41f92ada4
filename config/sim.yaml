# sim_node parameters (snake_sim/sim_node.py; docs/simulation.md has the model behind them
# and the generated table of every parameter with its default, unit and range).
# Only what differs from those defaults goes here, each with the reason (test/test_config_files.py
# refuses a restated default or an unknown name): the section is empty, sim_node runs on its
# defaults. n_segments comes from the shared /** section of config/snake.yaml. Floats are
# written as 0.0.
/**/sim_node:
  ros__parameters: {}
