"""vizloc_mcl."""
