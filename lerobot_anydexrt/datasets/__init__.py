"""Working with recorded LeRobotDatasets: reading them and writing copies (`copying`), re-retargeting their hand
actions from the raw glove stream (`reretarget`), and the copy a policy trains on (`training_copy`)."""
