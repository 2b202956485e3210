# expect: (document)
# Broken rule: the document is a list, not a mapping.
- format: lunarsweep.scenario/1
- name: x
