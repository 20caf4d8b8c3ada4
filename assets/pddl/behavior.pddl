; The approximate BEHAVIOR domain of the eaiw PDDL scaffold, written for this
; project. Objects keep their BDDL names with dots as underscores
; (jar_n_01_1); the robot is implicit. Action names are the EAI action names
; in lower case; a place action names the held object first, then the target
; (the EAI command names only the target). navigate_to has no EAI counterpart:
; the drop-navigation post-filter removes it. The helper facts (floor,
; openable, slicer, cleaning_tool, sink, cooker) are derived from object
; categories when a problem is drafted.
; Known gaps, on purpose (the model is asked to repair them): sizes of objects,
; the dishwasher's cleaning, soaking in a teapot, sliced parts.
(define (domain behavior)
  (:requirements :strips :typing :negative-preconditions :disjunctive-preconditions
                 :equality :quantified-preconditions :conditional-effects)
  (:types
    agent
    ; @instance-types
  )
  (:predicates
    (inside ?a - object ?b - object) (ontop ?a - object ?b - object)
    (nextto ?a - object ?b - object) (under ?a - object ?b - object)
    (onfloor ?a - object ?f - object) (touching ?a - object ?b - object)
    (cooked ?o - object) (dusty ?o - object) (frozen ?o - object) (open ?o - object)
    (stained ?o - object) (sliced ?o - object) (soaked ?o - object)
    (toggled_on ?o - object) (burnt ?o - object)
    (holding_rh ?o - object) (holding_lh ?o - object) (in_reach ?o - object)
    (floor ?o - object) (openable ?o - object) (slicer ?o - object)
    (cleaning_tool ?o - object) (sink ?o - object) (cooker ?o - object))

  (:action navigate_to
    :parameters (?o - object)
    :precondition (not (in_reach ?o))
    :effect (and (in_reach ?o)
                 (forall (?x - object)
                   (when (and (not (= ?x ?o)) (not (holding_rh ?x)) (not (holding_lh ?x)))
                         (not (in_reach ?x))))))

  (:action right_grasp
    :parameters (?o - object)
    :precondition (and (in_reach ?o) (not (floor ?o)) (not (holding_lh ?o))
      (not (exists (?h - object) (holding_rh ?h)))
      (not (exists (?c - object) (and (inside ?o ?c) (openable ?c) (not (open ?c))))))
    :effect (and (holding_rh ?o)
      (forall (?x - object)
        (and (not (inside ?o ?x)) (not (ontop ?o ?x)) (not (nextto ?o ?x))
             (not (nextto ?x ?o)) (not (under ?o ?x)) (not (onfloor ?o ?x))))))

  (:action left_grasp
    :parameters (?o - object)
    :precondition (and (in_reach ?o) (not (floor ?o)) (not (holding_rh ?o))
      (not (exists (?h - object) (holding_lh ?h)))
      (not (exists (?c - object) (and (inside ?o ?c) (openable ?c) (not (open ?c))))))
    :effect (and (holding_lh ?o)
      (forall (?x - object)
        (and (not (inside ?o ?x)) (not (ontop ?o ?x)) (not (nextto ?o ?x))
             (not (nextto ?x ?o)) (not (under ?o ?x)) (not (onfloor ?o ?x))))))

  (:action right_release
    :parameters (?o - object)
    :precondition (holding_rh ?o)
    :effect (not (holding_rh ?o)))

  (:action left_release
    :parameters (?o - object)
    :precondition (holding_lh ?o)
    :effect (not (holding_lh ?o)))

  (:action right_place_ontop
    :parameters (?o - object ?t - object)
    :precondition (and (holding_rh ?o) (in_reach ?t) (not (= ?o ?t)))
    :effect (and (not (holding_rh ?o))
                 (when (floor ?t) (onfloor ?o ?t))
                 (when (not (floor ?t)) (ontop ?o ?t))))

  (:action left_place_ontop
    :parameters (?o - object ?t - object)
    :precondition (and (holding_lh ?o) (in_reach ?t) (not (= ?o ?t)))
    :effect (and (not (holding_lh ?o))
                 (when (floor ?t) (onfloor ?o ?t))
                 (when (not (floor ?t)) (ontop ?o ?t))))

  (:action right_place_inside
    :parameters (?o - object ?t - object)
    :precondition (and (holding_rh ?o) (in_reach ?t) (not (= ?o ?t)) (not (floor ?t))
                       (or (not (openable ?t)) (open ?t)))
    :effect (and (not (holding_rh ?o)) (inside ?o ?t)))

  (:action left_place_inside
    :parameters (?o - object ?t - object)
    :precondition (and (holding_lh ?o) (in_reach ?t) (not (= ?o ?t)) (not (floor ?t))
                       (or (not (openable ?t)) (open ?t)))
    :effect (and (not (holding_lh ?o)) (inside ?o ?t)))

  (:action right_place_nextto
    :parameters (?o - object ?t - object)
    :precondition (and (holding_rh ?o) (in_reach ?t) (not (= ?o ?t)))
    :effect (and (not (holding_rh ?o)) (nextto ?o ?t) (nextto ?t ?o)))

  (:action left_place_nextto
    :parameters (?o - object ?t - object)
    :precondition (and (holding_lh ?o) (in_reach ?t) (not (= ?o ?t)))
    :effect (and (not (holding_lh ?o)) (nextto ?o ?t) (nextto ?t ?o)))

  (:action right_place_under
    :parameters (?o - object ?t - object)
    :precondition (and (holding_rh ?o) (in_reach ?t) (not (= ?o ?t)))
    :effect (and (not (holding_rh ?o)) (under ?o ?t)))

  (:action left_place_under
    :parameters (?o - object ?t - object)
    :precondition (and (holding_lh ?o) (in_reach ?t) (not (= ?o ?t)))
    :effect (and (not (holding_lh ?o)) (under ?o ?t)))

  (:action open
    :parameters (?o - object)
    :precondition (and (in_reach ?o) (openable ?o) (not (open ?o)) (not (toggled_on ?o))
      (or (not (exists (?h - object) (holding_rh ?h)))
          (not (exists (?h - object) (holding_lh ?h)))))
    :effect (open ?o))

  (:action close
    :parameters (?o - object)
    :precondition (and (in_reach ?o) (openable ?o) (open ?o))
    :effect (not (open ?o)))

  (:action toggle_on
    :parameters (?o - object)
    :precondition (and (in_reach ?o) (not (toggled_on ?o)) (not (open ?o)))
    :effect (toggled_on ?o))

  (:action toggle_off
    :parameters (?o - object)
    :precondition (and (in_reach ?o) (toggled_on ?o))
    :effect (not (toggled_on ?o)))

  (:action slice
    :parameters (?o - object)
    :precondition (and (in_reach ?o) (not (sliced ?o))
      (exists (?k - object) (and (slicer ?k) (or (holding_rh ?k) (holding_lh ?k)))))
    :effect (sliced ?o))

  (:action clean
    :parameters (?o - object)
    :precondition (and (in_reach ?o) (or (dusty ?o) (stained ?o))
      (exists (?t - object) (and (cleaning_tool ?t) (or (holding_rh ?t) (holding_lh ?t))
                                 (or (not (stained ?o)) (soaked ?t)))))
    :effect (and (not (dusty ?o)) (not (stained ?o))))

  (:action soak
    :parameters (?o - object)
    :precondition (and (not (soaked ?o))
      (exists (?s - object) (and (sink ?s) (toggled_on ?s) (inside ?o ?s))))
    :effect (soaked ?o))

  (:action dry
    :parameters (?o - object)
    :precondition (and (in_reach ?o) (soaked ?o))
    :effect (not (soaked ?o)))

  (:action freeze
    :parameters (?o - object)
    :precondition (and (in_reach ?o) (not (frozen ?o)))
    :effect (frozen ?o))

  (:action unfreeze
    :parameters (?o - object)
    :precondition (and (in_reach ?o) (frozen ?o))
    :effect (not (frozen ?o)))

  (:action cook
    :parameters (?o - object)
    :precondition (and (not (cooked ?o))
      (exists (?p - object) (and (cooker ?p) (or (inside ?o ?p) (ontop ?o ?p)))))
    :effect (cooked ?o)))
