"""Working with recorded LeRobotDatasets: reading them and writing copies (`copying`), and re-retargeting their
hand actions from the raw glove stream recorded in `action` (`reretarget`)."""
