"""Object set, grasp synthesis and the grasp dataset."""
