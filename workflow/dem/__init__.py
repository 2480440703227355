"""The DEM side: scenes, LIGGGHTS input decks, the mpirun runner."""
