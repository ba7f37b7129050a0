"""Working with recorded LeRobotDatasets: re-retargeting their hand actions from the raw glove stream."""
