"""vizloc_sim."""
