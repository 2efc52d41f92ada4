# target_node and seek_node parameters (snake_seek/target_node.py, snake_seek/seek_node.py;
# docs/seek.md has the generated tables with every default), given to both by sim.launch.py /
# robot.launch.py seek:=true, and the scene sim_node gets then. Only what differs from the
# defaults goes here, each with the reason (test/test_config_files.py): both nodes run on
# their defaults (the seek behaviour's were chosen by bench/seek.py, docs/seek.md).
/**/target_node:
  ros__parameters: {}

/**/seek_node:
  ros__parameters: {}

# sim.launch.py seek:=true only: the red can 2.5 m ahead, 20 deg left, and distractors
# (snake_sim.physics.scene.SEEK_SCENE). A params_file that sets scene overrides it.
/**/sim_node:
  ros__parameters:
    scene: seek                   # the can and the distractors instead of the cubes
