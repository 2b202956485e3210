# expect: (document)
# Broken rule: nothing but comments.
