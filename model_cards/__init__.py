"""Model-card templates (one markdown file per method), filled in when a checkpoint is saved."""
