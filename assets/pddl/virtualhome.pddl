; The approximate VirtualHome domain of the eaiw PDDL scaffold, written for this
; project. The character is implicit (one agent); an object is named
; <class>_<id>, e.g. washing_machine_1001, so a plan converts to EAI actions
; directly. Action names are the EAI action names in lower case. The did_*
; facts record that an action happened: they stand for VirtualHome's action
; goals (WATCH -> did_watch) in the goal of a problem.
; Known gaps, on purpose (the model is asked to repair them): no capacity of
; seats, no room-to-room reachability, pour and wipe move nothing.
(define (domain virtualhome)
  (:requirements :strips :typing :negative-preconditions :disjunctive-preconditions
                 :equality :quantified-preconditions :conditional-effects)
  (:predicates
    ; the character
    (sitting) (lying)
    (close ?o - object)          ; the character is close to ?o
    (facing ?o - object)
    (holds_rh ?o - object) (holds_lh ?o - object)
    (char_on ?o - object)        ; sitting or lying on ?o
    (in_room ?r - object)
    ; relations between objects
    (ontop ?a - object ?b - object)
    (inside ?a - object ?b - object)
    (near ?a - object ?b - object)
    (worn ?o - object)           ; clothes on the character
    ; object states
    (on ?o - object) (off ?o - object)
    (open ?o - object) (closed ?o - object)
    (plugged_in ?o - object) (plugged_out ?o - object)
    (clean ?o - object) (dirty ?o - object)
    ; object properties
    (is_room ?o - object)
    (grabbable ?o - object) (can_open ?o - object) (has_switch ?o - object)
    (has_plug ?o - object) (sittable ?o - object) (lieable ?o - object)
    (readable ?o - object) (lookable ?o - object) (drinkable ?o - object)
    (eatable ?o - object) (pourable ?o - object) (recipient ?o - object)
    (movable ?o - object) (clothes ?o - object) (person ?o - object)
    (containers ?o - object) (surfaces ?o - object)
    ; actions that happened (action goals)
    (did_watch) (did_lookat) (did_read) (did_touch) (did_push) (did_pull)
    (did_type) (did_drink) (did_eat) (did_grab) (did_wash) (did_rinse)
    (did_scrub) (did_wipe) (did_pour) (did_sleep) (did_wakeup) (did_switchoff)
    (did_switchon) (did_greet))

  (:action walk
    :parameters (?o - object)
    :precondition (and (not (sitting)) (not (lying)))
    :effect (and
      (close ?o)
      (forall (?x - object)
        (when (and (not (= ?x ?o)) (not (near ?x ?o)) (not (ontop ?x ?o))
                   (not (holds_rh ?x)) (not (holds_lh ?x)))
              (not (close ?x))))
      (forall (?x - object) (when (or (near ?x ?o) (ontop ?x ?o)) (close ?x)))
      (forall (?x - object) (when (and (inside ?x ?o) (can_open ?o)) (close ?x)))
      (forall (?x - object) (not (facing ?x)))
      (forall (?r - object)
        (when (and (is_room ?r) (or (= ?r ?o) (inside ?o ?r))) (in_room ?r)))
      (forall (?r - object)
        (when (and (is_room ?r) (not (= ?r ?o)) (not (inside ?o ?r))) (not (in_room ?r))))))

  (:action find
    :parameters (?o - object)
    :precondition (or (close ?o) (and (not (sitting)) (not (lying))))
    :effect (and
      (close ?o)
      (forall (?x - object)
        (when (and (not (= ?x ?o)) (not (near ?x ?o)) (not (ontop ?x ?o))
                   (not (holds_rh ?x)) (not (holds_lh ?x)))
              (not (close ?x))))
      (forall (?x - object) (when (or (near ?x ?o) (ontop ?x ?o)) (close ?x)))
      (forall (?x - object) (when (and (inside ?x ?o) (can_open ?o)) (close ?x)))
      (forall (?x - object) (not (facing ?x)))
      (forall (?r - object)
        (when (and (is_room ?r) (or (= ?r ?o) (inside ?o ?r))) (in_room ?r)))
      (forall (?r - object)
        (when (and (is_room ?r) (not (= ?r ?o)) (not (inside ?o ?r))) (not (in_room ?r))))))

  (:action run
    :parameters (?o - object)
    :precondition (and (not (sitting)) (not (lying)))
    :effect (and
      (close ?o)
      (forall (?x - object)
        (when (and (not (= ?x ?o)) (not (near ?x ?o)) (not (ontop ?x ?o))
                   (not (holds_rh ?x)) (not (holds_lh ?x)))
              (not (close ?x))))
      (forall (?x - object) (when (or (near ?x ?o) (ontop ?x ?o)) (close ?x)))
      (forall (?x - object) (when (and (inside ?x ?o) (can_open ?o)) (close ?x)))
      (forall (?x - object) (not (facing ?x)))
      (forall (?r - object)
        (when (and (is_room ?r) (or (= ?r ?o) (inside ?o ?r))) (in_room ?r)))
      (forall (?r - object)
        (when (and (is_room ?r) (not (= ?r ?o)) (not (inside ?o ?r))) (not (in_room ?r))))))

  (:action turnto
    :parameters (?o - object)
    :precondition (and)
    :effect (and (facing ?o)
                 (forall (?x - object) (when (not (= ?x ?o)) (not (facing ?x))))))

  (:action lookat
    :parameters (?o - object)
    :precondition (facing ?o)
    :effect (did_lookat))

  (:action pointat
    :parameters (?o - object)
    :precondition (facing ?o)
    :effect (and))

  (:action watch
    :parameters (?o - object)
    :precondition (and (lookable ?o) (facing ?o))
    :effect (did_watch))

  (:action grab
    :parameters (?o - object)
    :precondition (and
      (grabbable ?o) (close ?o) (not (holds_rh ?o)) (not (holds_lh ?o))
      (not (exists (?c - object) (and (inside ?o ?c) (closed ?c) (not (is_room ?c)))))
      (or (not (exists (?h - object) (holds_rh ?h)))
          (not (exists (?h - object) (holds_lh ?h)))))
    :effect (and
      (when (not (exists (?h - object) (holds_rh ?h))) (holds_rh ?o))
      (when (exists (?h - object) (holds_rh ?h)) (holds_lh ?o))
      (forall (?x - object)
        (when (not (is_room ?x)) (and (not (ontop ?o ?x)) (not (inside ?o ?x)))))
      (did_grab)))

  (:action open
    :parameters (?o - object)
    :precondition (and (can_open ?o) (closed ?o) (close ?o) (not (on ?o))
      (or (not (exists (?h - object) (holds_rh ?h)))
          (not (exists (?h - object) (holds_lh ?h)))))
    :effect (and (open ?o) (not (closed ?o))))

  (:action close
    :parameters (?o - object)
    :precondition (and (can_open ?o) (open ?o) (close ?o))
    :effect (and (closed ?o) (not (open ?o))))

  (:action switchon
    :parameters (?o - object)
    :precondition (and (has_switch ?o) (off ?o) (close ?o) (not (plugged_out ?o)))
    :effect (and (on ?o) (not (off ?o)) (did_switchon)))

  (:action switchoff
    :parameters (?o - object)
    :precondition (and (has_switch ?o) (on ?o) (close ?o))
    :effect (and (off ?o) (not (on ?o)) (did_switchoff)))

  (:action plugin
    :parameters (?o - object)
    :precondition (and (has_plug ?o) (plugged_out ?o) (close ?o))
    :effect (and (plugged_in ?o) (not (plugged_out ?o))))

  (:action plugout
    :parameters (?o - object)
    :precondition (and (has_plug ?o) (plugged_in ?o) (close ?o))
    :effect (and (plugged_out ?o) (not (plugged_in ?o))))

  (:action putback
    :parameters (?a - object ?b - object)
    :precondition (and (or (holds_rh ?a) (holds_lh ?a)) (close ?b) (not (= ?a ?b)))
    :effect (and (ontop ?a ?b) (near ?a ?b) (not (holds_rh ?a)) (not (holds_lh ?a))))

  (:action putin
    :parameters (?a - object ?b - object)
    :precondition (and (or (holds_rh ?a) (holds_lh ?a)) (close ?b) (not (= ?a ?b))
                       (or (not (can_open ?b)) (open ?b)))
    :effect (and (inside ?a ?b) (near ?a ?b) (not (holds_rh ?a)) (not (holds_lh ?a))))

  (:action drop
    :parameters (?o - object)
    :precondition (or (holds_rh ?o) (holds_lh ?o))
    :effect (and (not (holds_rh ?o)) (not (holds_lh ?o))))

  (:action puton
    :parameters (?o - object)
    :precondition (and (clothes ?o) (or (holds_rh ?o) (holds_lh ?o)))
    :effect (and (worn ?o) (not (holds_rh ?o)) (not (holds_lh ?o))))

  (:action putoff
    :parameters (?o - object)
    :precondition (worn ?o)
    :effect (not (worn ?o)))

  (:action sit
    :parameters (?o - object)
    :precondition (and (sittable ?o) (close ?o) (not (sitting)))
    :effect (and (sitting) (char_on ?o)))

  (:action lie
    :parameters (?o - object)
    :precondition (and (lieable ?o) (close ?o) (not (lying)))
    :effect (and (lying) (char_on ?o)))

  (:action standup
    :parameters ()
    :precondition (or (sitting) (lying))
    :effect (and (not (sitting)) (not (lying))
                 (forall (?x - object) (not (char_on ?x)))))

  (:action sleep
    :parameters ()
    :precondition (or (sitting) (lying))
    :effect (did_sleep))

  (:action wakeup
    :parameters ()
    :precondition (or (sitting) (lying))
    :effect (did_wakeup))

  (:action touch
    :parameters (?o - object)
    :precondition (and (close ?o)
      (not (exists (?c - object) (and (inside ?o ?c) (closed ?c) (not (is_room ?c))))))
    :effect (did_touch))

  (:action push
    :parameters (?o - object)
    :precondition (and (close ?o)
      (or (not (exists (?h - object) (holds_rh ?h)))
          (not (exists (?h - object) (holds_lh ?h)))))
    :effect (did_push))

  (:action pull
    :parameters (?o - object)
    :precondition (and (movable ?o) (close ?o)
      (or (not (exists (?h - object) (holds_rh ?h)))
          (not (exists (?h - object) (holds_lh ?h)))))
    :effect (did_pull))

  (:action read
    :parameters (?o - object)
    :precondition (and (readable ?o) (or (holds_rh ?o) (holds_lh ?o)))
    :effect (did_read))

  (:action type
    :parameters (?o - object)
    :precondition (close ?o)
    :effect (did_type))

  (:action drink
    :parameters (?o - object)
    :precondition (and (or (drinkable ?o) (recipient ?o)) (or (holds_rh ?o) (holds_lh ?o)))
    :effect (did_drink))

  (:action eat
    :parameters (?o - object)
    :precondition (and (eatable ?o) (close ?o))
    :effect (did_eat))

  (:action pour
    :parameters (?a - object ?b - object)
    :precondition (and (or (pourable ?a) (drinkable ?a)) (recipient ?b)
                       (or (holds_rh ?a) (holds_lh ?a)) (close ?b))
    :effect (did_pour))

  (:action wash
    :parameters (?o - object)
    :precondition (close ?o)
    :effect (and (clean ?o) (not (dirty ?o)) (did_wash)))

  (:action rinse
    :parameters (?o - object)
    :precondition (close ?o)
    :effect (and (clean ?o) (not (dirty ?o)) (did_rinse)))

  (:action scrub
    :parameters (?o - object)
    :precondition (close ?o)
    :effect (and (clean ?o) (not (dirty ?o)) (did_scrub)))

  (:action wipe
    :parameters (?o - object)
    :precondition (and (close ?o)
      (or (exists (?h - object) (holds_rh ?h)) (exists (?h - object) (holds_lh ?h))))
    :effect (and (clean ?o) (not (dirty ?o)) (did_wipe)))

  (:action greet
    :parameters (?o - object)
    :precondition (person ?o)
    :effect (did_greet)))
