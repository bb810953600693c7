"""What simulates: the compiled scene, the hand model read from it, contact sensors, batches."""
