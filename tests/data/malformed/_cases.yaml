# Expected error of every malformed model file in this directory (read by tests/test_model.py).
#   field:   ModelError.field, also named in the message ("field <field>"); null = no field
#   value:   ModelError.value, quoted in the message as "(value: <repr>)"; omit when none
#   message: a fragment the message must contain
#   error:   the exception class (default ModelError; ExpressionError for the expression parser)
#   xfail:   a known engine bug (reported to the lead); the case must fail until it is fixed
unknown_symbol.yaml:
  field: equations[0]
  value: q
  message: unknown symbol 'q'
  error: ExpressionError
sin_of_non_angle.yaml:
  field: equations[0]
  value: sin(x)
  message: sin() of x, which is not a declared angle
  error: ExpressionError
trig_of_expression.yaml:
  field: equations[0]
  value: cos(2*theta)
  message: not a declared angle
  error: ExpressionError
exp.yaml:
  field: equations[0]
  value: exp(theta)
  message: function exp is not allowed
  error: ExpressionError
float_exponent.yaml:
  field: equations[0]
  value: p1**2.0
  message: float exponents are not allowed
  error: ExpressionError
negative_exponent.yaml:
  field: equations[0]
  value: x**-1
  message: negative exponents make the model non-polynomial
  error: ExpressionError
exponent_too_large.yaml:
  field: equations[0]
  value: x**65
  message: exponent larger than 64
  error: ExpressionError
division_by_symbol.yaml:
  field: equations[0]
  value: x/p1
  message: division by a non-constant expression
  error: ExpressionError
sqrt_of_expression.yaml:
  field: equations[0]
  value: sqrt(x)
  message: sqrt() takes a number
  error: ExpressionError
string_constant.yaml:
  field: equations[0]
  value: "'abc'"
  message: constant of type str is not allowed
  error: ExpressionError
syntax_error.yaml:
  field: equations[0]
  value: p1*x - p2*y +
  message: syntax error
  error: ExpressionError
dunder_import.yaml:
  field: equations[0]
  value: __import__('os').system('touch /tmp/cas_plugin_malformed_pwned')
  message: function __import__('os').system is not allowed
  error: ExpressionError
attribute_access.yaml:
  field: equations[0]
  value: p1.real
  message: Attribute is not allowed
  error: ExpressionError
lambda.yaml:
  field: equations[0]
  value: "(lambda: p1)()"
  message: "function lambda: p1 is not allowed"
  error: ExpressionError
bare_angle.yaml:
  field: equations[0]
  value: theta
  message: theta
missing_equations.yaml:
  field: equations
  message: missing required field
empty_equations.yaml:
  field: equations
  message: empty list
duplicate_parameter.yaml:
  field: parameters[2]
  value: p1
  message: duplicate name
angle_not_sensor.yaml:
  field: angles[0]
  value: phi
  message: angle is not a sensor
parameter_is_sensor.yaml:
  field: parameters
  value: x
  message: declared both as parameter and sensor
unknown_field.yaml:
  field: constraint
  message: unknown field
invalid_yaml.yaml:
  field: null
  message: invalid YAML at line 4
sensors_not_list.yaml:
  field: sensors
  value: theta, x, y
  message: must be a list of names
unused_parameter.yaml:
  field: parameters
  value: p3
  message: parameter appears in no equation or constraint
equation_without_sensor.yaml:
  field: equations[1]
  value: p1 - 2*p2
  message: equation does not involve any sensor
identically_zero.yaml:
  field: equations[1]
  value: x - x
  message: expression is identically zero
reserved_name.yaml:
  field: parameters[0]
  value: pi
  message: reserved name
invalid_name.yaml:
  field: sensors[1]
  value: 2x
  message: not a valid name
bad_model_name.yaml:
  field: name
  value: my model!
  message: not a valid model name
known_not_declared.yaml:
  field: known[0]
  value: p9
  message: known parameter is not declared
sensor_in_constraint.yaml:
  field: constraints[0]
  value: x
  message: unknown symbol 'x'
  error: ExpressionError
quantity_with_sensor.yaml:
  field: quantities.offset[0]
  value: x
  message: unknown symbol 'x'
  error: ExpressionError
top_level_list.yaml:
  field: null
  value: list
  message: a model file must be a mapping
python_tag.yaml:
  field: null
  message: invalid YAML at line 2
empty_sensors.yaml:
  field: sensors
  message: empty list
title_not_string.yaml:
  field: title
  value: 42
  message: must be a string
duplicate_key.yaml:
  field: equations
  message: duplicate
wrench_not_a_line.yaml:
  field: wrenches[0]
  value: [1, 0, x]
  message: a line of action is a mapping with force, point and optionally direction
wrench_wrong_size.yaml:
  field: wrenches[0].force
  value: [0, 0, 1, 0]
  message: a vector of 3 components (planar 2)
wrench_unknown_symbol.yaml:
  field: wrenches[0].point[2]
  value: q
  message: unknown symbol 'q'
  error: ExpressionError
