# The farvoxels executable (renderer issue).
