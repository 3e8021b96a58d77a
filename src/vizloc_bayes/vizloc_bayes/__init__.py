"""vizloc_bayes."""
