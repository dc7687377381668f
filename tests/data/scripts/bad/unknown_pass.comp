# expect: E212
D = render("scene.json", pass="colour") over A over B over C
