# Component built here; see the README's layout section.
