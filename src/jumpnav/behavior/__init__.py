"""Behaviour: the walk / stand / jump state machine, jump selection, the closed navigation loop."""
