"""Pieces shared by the three play policies: config fields, networks and losses, the policy layer, processors."""
