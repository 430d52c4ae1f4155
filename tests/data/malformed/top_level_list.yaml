# a model file is a mapping, not a list
- name: top-level-list
  sensors: [x]
