"""MuJoCo simulation: hand model, grasp execution check, depth camera, rendering."""
