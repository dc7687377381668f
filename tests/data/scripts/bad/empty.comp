# expect: E109
# only comments

